"""What several subcommands share: option help texts, argument checks and strict JSON."""
from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

from cpva_mbs.core.errors import ModelError

FULL_HISTORY_HELP = ("store every solver step of every coordinate and diagnostic (default: compact results, "
                     "exact for %%Att, amplitudes, swing and contact extremes)")
NO_LIMITS_HELP = ("run even beyond the size limits (steps, coordinates, result memory, steps per period; "
                  "docs/model-files.md, 'Limits')")
RAMP_WINDOW_HELP = ("accept a steady window that starts inside the excitation ramp (a quick run); "
                    "the %%Att is then marked 'window inside the ramp'")


def check_positive_seconds(flag: str, value: float | None) -> None:
    """Refuse a time option (s) that is given but not a finite number > 0.

    Raises
    ------
    ModelError
        Naming ``flag``.
    """
    if value is not None and not (math.isfinite(value) and value > 0):
        raise ModelError(f"expected a positive number of seconds, got {value!r}", field=flag)


def default_out_dir(model_path: str | Path, suffix: str) -> Path:
    """The default output folder of a subcommand: ``results/<model stem>_<suffix>``, or
    ``results/<model stem>`` when the stem already ends in ``_<suffix>`` (a model file
    ``x_run_up.toml`` gives ``results/x_run_up``, not ``results/x_run_up_run_up``)."""
    stem = Path(model_path).stem
    return Path("results") / (stem if stem.endswith(f"_{suffix}") else f"{stem}_{suffix}")


def strict_json(data: dict[str, Any]) -> dict[str, Any]:
    """``data`` for strict JSON: NaN/inf become null, listed under ``"undefined"`` with why."""
    from cpva_mbs.core.fileio import json_safe

    reasons: dict[str, str] = {}
    data = json_safe(data, reasons)
    if reasons:
        data["undefined"] = reasons
    return data


def parse_set(items: list[str]) -> dict:
    """``--set FIELD=VALUE`` options -> ``{field: value}`` (VALUE as TOML, a bare word a string)."""
    out = {}
    for item in items:
        if "=" not in item:
            raise ModelError(f"expected FIELD=VALUE, got {item!r}", field="--set")
        key, text = item.split("=", 1)
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text  # a bare word is a string
        except RecursionError:
            from cpva_mbs.model.reader import TOO_DEEP

            raise ModelError(f"{key.strip()}: {TOO_DEEP}", field="--set") from None
        out[key.strip()] = value
    return out
