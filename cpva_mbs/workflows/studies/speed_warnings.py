"""Which runs of a study ran off their nominal speed (their summaries' speed warnings), in one
line for the report and the command's table."""
from __future__ import annotations

import math

import numpy as np


def _departure(s: dict) -> float:
    """A summary's ``speed_departure`` (-), NaN when it gives none."""
    value = s.get("speed_departure")
    return float(value) if isinstance(value, (int, float)) else math.nan


def speed_warnings(summaries: list[tuple[str, dict]]) -> dict:
    """The speed warnings of a set of runs (:attr:`Attenuation.speed_warning`): how many of
    the complete runs warned and the one whose speed departed most.

    Parameters
    ----------
    summaries : list of (name, summary)
        The runs' case summaries.

    Returns
    -------
    dict
        ``"complete"`` (runs with an attenuation analysis), ``"warned"`` (of them, those with a
        speed warning), ``"worst"`` (the warned run with the largest ``speed_departure``:
        ``(name, departure [-], mean speed rpm, nominal speed rpm)``, or None) and
        ``"largest"`` (the largest departure of any complete run [-], NaN when none has one).
    """
    done = [(n, s) for n, s in summaries if s and s.get("status") == "complete"]
    warned = [(n, s) for n, s in done if s.get("speed_warning")]
    worst = None
    if warned:
        name, s = max(warned, key=lambda item: (np.nan_to_num(_departure(item[1]), nan=-1.0)))
        worst = (name, _departure(s), s.get("mean_speed_rpm"), s.get("speed_nominal_rpm"))
    known = [_departure(s) for _, s in done if math.isfinite(_departure(s))]
    return {"complete": len(done), "warned": len(warned), "worst": worst,
            "largest": max(known) if known else math.nan}


def speed_warning_text(info: dict, what: str) -> str:
    """One line on :func:`speed_warnings`' ``info``, the runs called ``what`` (``"points"``,
    ``"samples"``): how many warned and the worst departure, or that none did."""
    from cpva_mbs.core.signals import SPEED_WARNING_FRACTION

    largest = info["largest"]
    if not info["warned"]:
        tail = f" (largest departure {100 * largest:.3g} %)" if math.isfinite(largest) else ""
        return f"no speed warnings{tail}"
    name, dep, mean, nominal = info["worst"]
    at = (f": {mean:.2f} rpm with absorbers, nominal {nominal:.2f} rpm"
          if isinstance(mean, (int, float)) and isinstance(nominal, (int, float)) else "")
    return (f"speed warnings: {info['warned']} of {info['complete']} complete {what} ran with a mean speed more than "
            f"{100 * SPEED_WARNING_FRACTION:g} % off the nominal; the worst departure {100 * dep:.3g} % of either "
            f"run, with absorbers or baseline ({name}{at})")


def capitalised(line: str) -> str:
    """A line of :func:`speed_warning_text` with its first letter capitalised, to start a
    report's sentence."""
    return line[:1].upper() + line[1:]
