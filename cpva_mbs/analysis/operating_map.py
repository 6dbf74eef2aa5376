"""Operating map: the steady results of each absorber design on a rotor speed x load grid.

An operating-map study runs one steady case per grid point (mean rotor speed in rpm x load
fraction of full load) for each design. :class:`OperatingMap` gathers what those runs reported
(%Att and its order-wise parts, docs/theory.md §9; the largest swing; whether the run stopped
at the swing limit, docs/theory.md §10; the rollers' friction use and normal force; the
window's mean speed, its departure from the nominal speed and whether the orders were read
in time or in the rotor's angle, docs/theory.md "Orders in the rotor's angle"; the rattle
over the window: impact count, impacts per second and the largest impact velocity,
:mod:`cpva_mbs.analysis.rattle`) into
arrays on the grid, and answers the questions of the map: below which speed a design's
attenuation drops under a level, up to which speed it saturates. Nothing is simulated or
recomputed here: the arrays are the runs' own numbers; the derived quantities are ratios,
comparisons and linear interpolation between grid points.
"""
from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from cpva_mbs.core.fileio import atomic_open
from cpva_mbs.core.units import RAD_TO_DEG

__all__ = ["OperatingMap", "RATTLE_QUANTITIES", "STATUSES", "quantity_label"]

STATUSES = ("complete", "saturated", "failed", "missing")
"""Known point statuses: the run finished (``"complete"``), it stopped when a swing reached the
design's limit (``"saturated"``), it failed, or no run reported this grid point
(``"missing"``, set by :meth:`OperatingMap.from_rows`). Other strings are kept as given and
count as not saturated."""

_ARRAYS = ("percent", "max_swing", "max_friction_use", "min_normal_force")
_ROW_KEY = {"percent": "percent", "max_swing": "max_swing", "max_friction_use": "max_friction_use",
            "min_normal_force": "min_normal_force_n"}
_SPEED_ARRAYS = ("mean_speed_rpm", "speed_departure")
"""Optional per-point arrays read from the rows' keys of the same name (NaN when absent)."""
_RATTLE_ARRAYS = ("impacts", "impacts_per_s", "max_impact_velocity_m_s")
"""Optional per-point rattle arrays over the analysis window, read from the rows' keys of the
same name (NaN when absent: the run's history does not give its impacts)."""
RATTLE_QUANTITIES = ("impacts", "impacts_per_s", "max_impact_velocity", "max_impact_velocity_m_s")
"""The :meth:`OperatingMap.quantity` names of the rattle arrays."""
ORDERS_IN = ("time", "angle")
"""Where a point's orders were read (:attr:`OperatingMap.orders_in`): at the nominal speed's
frequencies, or in the rotor's angle (the case's ``analysis_reference``)."""
_ORDER_COLUMN = re.compile(r"^order_(?P<label>.+)_percent$")


def _number(value: Any, what: str) -> float:
    """``value`` as a float; None (or a missing key) is NaN."""
    if value is None or (isinstance(value, str) and not value.strip()):
        return math.nan
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"operating map: {what} must be a number or None, got {value!r}") from None


def quantity_label(name: str) -> str:
    """Axis / colour-bar label of a :meth:`OperatingMap.quantity` name, with its unit."""
    if name == "percent":
        return "%Att [%]"
    if name.startswith("order:"):
        return f"order {name.split(':', 1)[1]} attenuation [%]"
    return {"swing_ratio": "largest swing / swing limit [-]", "max_swing": "largest swing [rad]",
            "max_swing_deg": "largest swing [deg]", "max_friction_use": "friction use |F_t|/(mu_s F_n) [-]",
            "min_normal_force": "smallest normal force [N]", "min_normal_force_n": "smallest normal force [N]",
            "saturated": "saturated [1 = yes]", "impacts": "impacts in the window [-]",
            "impacts_per_s": "impacts per second [1/s]", "max_impact_velocity": "largest impact velocity [m/s]",
            "max_impact_velocity_m_s": "largest impact velocity [m/s]"}.get(name, name)


def is_percent(name: str) -> bool:
    """Whether a quantity is an attenuation in % (its threshold is labelled ``"80 %"``)."""
    return name == "percent" or name.startswith("order:")


@dataclass
class OperatingMap:
    """Steady results of each design on a rotor speed x load grid.

    Arrays of shape (groups, n_load, n_speed) are indexed ``[design, load, speed]``.

    Attributes
    ----------
    speed_rpm : ndarray, shape (n_speed,)
        Mean rotor speeds of the grid, rpm, strictly increasing.
    load : ndarray, shape (n_load,)
        Load fractions of full load [-], strictly increasing.
    groups : tuple of str
        Design labels (e.g. ``"PM"``, ``"CONV-T"``), in the order given.
    percent : ndarray
        %Att (docs/theory.md §9), %; NaN where not computed.
    orderwise : dict of str -> ndarray
        Order label (e.g. ``"1"``) -> order-wise attenuation ``100 (1 - A_with/A_without)``, %.
    max_swing : ndarray
        Largest |swing| of any pendulum of the design, rad; NaN if unknown.
    swing_limit : ndarray, shape (groups,)
        Largest |swing| the design can reach, rad; NaN when nothing stops it (point mass).
    status : ndarray of str
        ``"complete"``, ``"saturated"`` (the run stopped at the limit), ``"failed"`` or
        ``"missing"`` (see :data:`STATUSES`).
    max_friction_use : ndarray
        Largest friction use of the rollers |F_t|/(mu_s F_n) [-]; NaN without rollers.
    min_normal_force : ndarray
        Smallest roller normal force, N; NaN without rollers.
    title : str
    percent_reason : ndarray of str or None
        Why a complete run's %Att is undefined (NaN), e.g. zero excitation (the case's
        ``attenuation_percent_reason``); ``""`` where it is defined or not known. Such a point
        is *undefined* (:meth:`undefined`): never counted as passing.
    mean_speed_rpm : ndarray or None
        Mean rotor speed over the analysis window of the run with absorbers, rpm; NaN where
        not known (a run that did not complete).
    speed_departure : ndarray or None
        Largest relative departure of the speed from the nominal (grid) speed over the window
        of either run (the case's ``speed_departure``) [-]; NaN where not known.
    orders_in : ndarray of str or None
        ``"time"`` or ``"angle"`` (:data:`ORDERS_IN`): where the point's orders were read
        (the case's ``analysis_reference``); ``""`` where not known.
    impacts : ndarray or None
        Impacts of the design's pendula (summed) over the analysis window [-]; NaN where the
        run's history does not give them (no contact diagnostics, or not computed).
    impacts_per_s : ndarray or None
        ``impacts`` over the window's duration, 1/s; NaN where not known.
    max_impact_velocity_m_s : ndarray or None
        Largest impact velocity over the window, m/s; NaN where not known or without impacts
        (``impacts`` 0).
    """

    speed_rpm: np.ndarray
    load: np.ndarray
    groups: tuple[str, ...]
    percent: np.ndarray
    orderwise: dict[str, np.ndarray]
    max_swing: np.ndarray
    swing_limit: np.ndarray
    status: np.ndarray
    max_friction_use: np.ndarray
    min_normal_force: np.ndarray
    title: str = ""
    percent_reason: np.ndarray | None = None
    mean_speed_rpm: np.ndarray | None = None
    speed_departure: np.ndarray | None = None
    orders_in: np.ndarray | None = None
    impacts: np.ndarray | None = None
    impacts_per_s: np.ndarray | None = None
    max_impact_velocity_m_s: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.speed_rpm = np.asarray(self.speed_rpm, float)
        self.load = np.asarray(self.load, float)
        self.groups = tuple(str(g) for g in self.groups)
        for name, axis in (("speed_rpm", self.speed_rpm), ("load", self.load)):
            if axis.ndim != 1 or not len(axis) or not np.all(np.isfinite(axis)) or np.any(np.diff(axis) <= 0):
                raise ValueError(f"OperatingMap.{name}: expected a non-empty, finite, strictly increasing 1-D "
                                 f"array, got {axis!r}")
        if not self.groups or len(set(self.groups)) != len(self.groups):
            raise ValueError(f"OperatingMap.groups: expected distinct design labels, got {self.groups!r}")
        shape = (len(self.groups), len(self.load), len(self.speed_rpm))
        for name in _ARRAYS:
            value = np.asarray(getattr(self, name), float)
            if value.shape != shape:
                raise ValueError(f"OperatingMap.{name}: expected shape {shape} (groups, load, speed), "
                                 f"got {value.shape}")
            setattr(self, name, value)
        self.orderwise = {str(k): np.asarray(v, float) for k, v in self.orderwise.items()}
        for label, value in self.orderwise.items():
            if value.shape != shape:
                raise ValueError(f"OperatingMap.orderwise[{label!r}]: expected shape {shape}, got {value.shape}")
        self.swing_limit = np.asarray(self.swing_limit, float)
        if self.swing_limit.shape != shape[:1]:
            raise ValueError(f"OperatingMap.swing_limit: expected shape {shape[:1]} (one per group), "
                             f"got {self.swing_limit.shape}")
        self.status = np.asarray(self.status, str)
        if self.status.shape != shape:
            raise ValueError(f"OperatingMap.status: expected shape {shape}, got {self.status.shape}")
        if self.percent_reason is None:
            self.percent_reason = np.full(shape, "", dtype=object).astype(str)
        self.percent_reason = np.asarray(self.percent_reason, str)
        if self.percent_reason.shape != shape:
            raise ValueError(f"OperatingMap.percent_reason: expected shape {shape}, got {self.percent_reason.shape}")
        for name in (*_SPEED_ARRAYS, *_RATTLE_ARRAYS):
            value = np.full(shape, np.nan) if getattr(self, name) is None else np.asarray(getattr(self, name), float)
            if value.shape != shape:
                raise ValueError(f"OperatingMap.{name}: expected shape {shape}, got {value.shape}")
            setattr(self, name, value)
        self.orders_in = (np.full(shape, "", dtype=object) if self.orders_in is None
                          else np.asarray(self.orders_in, dtype=object)).astype(str)
        if self.orders_in.shape != shape:
            raise ValueError(f"OperatingMap.orders_in: expected shape {shape}, got {self.orders_in.shape}")
        unknown = sorted(set(self.orders_in.ravel().tolist()) - {"", *ORDERS_IN})
        if unknown:
            raise ValueError(f"OperatingMap.orders_in: expected 'time', 'angle' or '' (not known), got {unknown}")

    # -- construction --------------------------------------------------------------------
    @classmethod
    def from_rows(cls, rows: Sequence[Mapping[str, Any]], title: str = "", *,
                  groups: Sequence[str] | None = None, speed_rpm: Sequence[float] | None = None,
                  load: Sequence[float] | None = None) -> "OperatingMap":
        """The map of one row per (design, grid point).

        Parameters
        ----------
        rows : sequence of dict
            Keys: ``"group"``, ``"speed_rpm"`` (rpm), ``"load"`` [-] (required);
            ``"percent"`` (%), ``"orderwise_percent"`` (dict order label -> %), ``"max_swing"``
            (rad), ``"swing_limit"`` (rad, None without a limit), ``"status"`` (default
            ``"complete"``), ``"max_friction_use"`` [-], ``"min_normal_force_n"`` (N),
            ``"percent_reason"`` (why the %Att is undefined), ``"mean_speed_rpm"`` (rpm),
            ``"speed_departure"`` [-], ``"orders_in"`` (``"time"`` or ``"angle"``),
            ``"impacts"`` [-], ``"impacts_per_s"`` (1/s), ``"max_impact_velocity_m_s"`` (m/s).
            A missing key or None is NaN (``""`` for the strings).
        title : str
        groups : sequence of str or None
            Design labels in their order (default: as they first appear in ``rows``); a design
            without rows is kept, every point ``"missing"``.
        speed_rpm, load : sequence of float or None
            The grid (default: the sorted distinct speeds and loads of ``rows``). A grid point
            no row reports is NaN with status ``"missing"``.

        Raises
        ------
        ValueError
            A duplicate (group, speed, load); a row off the given grid or of an unknown group;
            a design whose rows give different swing limits; a non-number.
        """
        rows = list(rows)
        parsed = []
        for k, row in enumerate(rows):
            try:
                key = (str(row["group"]), float(row["speed_rpm"]), float(row["load"]))
            except KeyError as exc:
                raise ValueError(f"operating map row {k}: missing key {exc.args[0]!r} "
                                 "(every row needs 'group', 'speed_rpm' and 'load')") from None
            if not (math.isfinite(key[1]) and math.isfinite(key[2])):
                raise ValueError(f"operating map row {k}: speed_rpm and load must be finite, got {key[1:]}")
            parsed.append((key, row))
        if groups is None:
            groups = list(dict.fromkeys(key[0] for key, _ in parsed))
        groups = tuple(str(g) for g in groups)
        speeds = np.array(sorted({key[1] for key, _ in parsed}) if speed_rpm is None else speed_rpm, float)
        loads = np.array(sorted({key[2] for key, _ in parsed}) if load is None else load, float)
        if not groups or not len(speeds) or not len(loads):
            raise ValueError("operating map: no rows, and no groups or grid given")
        g_index = {g: i for i, g in enumerate(groups)}
        s_index = {s: i for i, s in enumerate(speeds.tolist())}
        l_index = {x: i for i, x in enumerate(loads.tolist())}
        shape = (len(groups), len(loads), len(speeds))
        arrays = {name: np.full(shape, np.nan) for name in _ARRAYS}
        status = np.full(shape, "missing", dtype=object)
        reasons = np.full(shape, "", dtype=object)
        speeds_at = {name: np.full(shape, np.nan) for name in (*_SPEED_ARRAYS, *_RATTLE_ARRAYS)}
        orders_in = np.full(shape, "", dtype=object)
        labels = list(dict.fromkeys(str(o) for _, row in parsed for o in (row.get("orderwise_percent") or {})))
        orderwise = {label: np.full(shape, np.nan) for label in labels}
        limits: list[list[float]] = [[] for _ in groups]
        seen: dict[tuple[str, float, float], int] = {}
        for k, (key, row) in enumerate(parsed):
            group, speed, frac = key
            if key in seen:
                raise ValueError(f"operating map: rows {seen[key]} and {k} are both design {group!r} at "
                                 f"{speed:g} rpm, load {frac:g}")
            seen[key] = k
            try:
                at = (g_index[group], l_index[frac], s_index[speed])
            except KeyError:
                raise ValueError(f"operating map row {k}: design {group!r} at {speed:g} rpm, load {frac:g} is "
                                 f"not on the map (designs {list(groups)}, speeds {speeds.tolist()} rpm, "
                                 f"loads {loads.tolist()})") from None
            for name in _ARRAYS:
                arrays[name][at] = _number(row.get(_ROW_KEY[name]), f"row {k} {_ROW_KEY[name]!r}")
            for label, value in (row.get("orderwise_percent") or {}).items():
                orderwise[str(label)][at] = _number(value, f"row {k} orderwise_percent[{label!r}]")
            status[at] = str(row.get("status") or "complete")
            reasons[at] = str(row.get("percent_reason") or "")
            for name in (*_SPEED_ARRAYS, *_RATTLE_ARRAYS):
                speeds_at[name][at] = _number(row.get(name), f"row {k} {name!r}")
            where = str(row.get("orders_in") or "")
            if where not in ("", *ORDERS_IN):
                raise ValueError(f"operating map row {k} 'orders_in': expected 'time' or 'angle', got {where!r}")
            orders_in[at] = where
            limit = _number(row.get("swing_limit"), f"row {k} 'swing_limit'")
            if math.isfinite(limit):
                limits[at[0]].append(limit)
        swing_limit = np.full(len(groups), np.nan)
        for i, values in enumerate(limits):
            if values:
                if max(values) - min(values) > 1e-12 * max(abs(v) for v in values):
                    raise ValueError(f"operating map: design {groups[i]!r} reports different swing limits "
                                     f"{sorted(set(values))} rad; a design has one")
                swing_limit[i] = values[0]
        return cls(speeds, loads, groups, arrays["percent"], orderwise, arrays["max_swing"], swing_limit,
                   status.astype(str), arrays["max_friction_use"], arrays["min_normal_force"], title,
                   reasons.astype(str), speeds_at["mean_speed_rpm"], speeds_at["speed_departure"],
                   orders_in.astype(str), speeds_at["impacts"], speeds_at["impacts_per_s"],
                   speeds_at["max_impact_velocity_m_s"])

    @classmethod
    def from_csv(cls, path: str | Path, title: str = "") -> "OperatingMap":
        """Read a file written by :meth:`to_csv` (the derived columns are recomputed, not read)."""
        with open(path, newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            orders = [(m["label"], name) for name in reader.fieldnames or () if (m := _ORDER_COLUMN.match(name))]
            rows = [{"group": r["group"], "speed_rpm": r["speed_rpm"], "load": r["load"], "status": r["status"],
                     "percent": r["percent"], "max_swing": r["max_swing_rad"],
                     "swing_limit": r["swing_limit_rad"] or None, "max_friction_use": r["max_friction_use"],
                     "min_normal_force_n": r["min_normal_force_n"], "percent_reason": r.get("percent_reason"),
                     "mean_speed_rpm": r.get("mean_speed_rpm"), "speed_departure": r.get("speed_departure"),
                     "orders_in": r.get("orders_in"),
                     **{name: r.get(name) for name in _RATTLE_ARRAYS},
                     "orderwise_percent": {label: r[name] for label, name in orders}} for r in reader]
        return cls.from_rows(rows, title)

    # -- derived quantities --------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int, int]:
        """(groups, n_load, n_speed)."""
        return self.percent.shape

    @property
    def swing_ratio(self) -> np.ndarray:
        """Largest swing over the design's swing limit [-], (groups, n_load, n_speed); NaN
        where the design has no limit or the swing is unknown."""
        limit = np.where(self.swing_limit > 0, self.swing_limit, np.nan)
        return self.max_swing / limit[:, None, None]

    @property
    def saturated(self) -> np.ndarray:
        """Boolean (groups, n_load, n_speed): the run stopped at the limit, or its largest swing
        reached the limit (swing_ratio >= 1)."""
        with np.errstate(invalid="ignore"):
            return (self.status == "saturated") | (self.swing_ratio >= 1.0)

    def undefined(self, quantity: str = "percent") -> np.ndarray:
        """Boolean (groups, n_load, n_speed): the run completed and did not saturate, but its
        ``quantity`` is NaN (e.g. %Att over zero excitation: 0/0, :attr:`percent_reason`).
        Such a point is shown as undefined and never counts as passing a level. For a rattle
        quantity (:data:`RATTLE_QUANTITIES`): the run completed (its swing may have reached the
        slot end) and its impacts are not known (a point without impacts is defined: it has
        no impact velocity because nothing struck)."""
        if quantity in RATTLE_QUANTITIES:
            return (self.status == "complete") & np.isnan(self.impacts)
        return (self.status == "complete") & ~self.saturated & np.isnan(self.quantity(quantity))

    def lowest(self, group: str, quantity: str = "percent") -> list[dict[str, Any]]:
        """Per load: the lowest ``quantity`` of design ``group`` over its complete runs with a
        value, and what that minimum leaves out.

        Returns
        -------
        list of dict, one per load
            ``"value"`` (NaN when no complete run has one), ``"saturated"`` (points that
            reached the limit: they stopped and have no value, so the minimum cannot include
            them), ``"undefined"`` (complete runs whose value is undefined), ``"other"``
            (failed or missing points), ``"reasons"`` (the distinct reasons of the undefined
            points).
        """
        g = self.group_index(group)
        values, saturated, undefined = self.quantity(quantity)[g], self.saturated[g], self.undefined(quantity)[g]
        out = []
        for i in range(len(self.load)):
            ok = (self.status[g, i] == "complete") & ~saturated[i] & np.isfinite(values[i])
            out.append({"value": float(values[i][ok].min()) if ok.any() else math.nan,
                        "saturated": int(saturated[i].sum()), "undefined": int(undefined[i].sum()),
                        "other": int((~ok & ~saturated[i] & ~undefined[i]).sum()),
                        "reasons": sorted({str(r) for r in self.percent_reason[g, i][undefined[i]] if str(r)})})
        return out

    def row_undefined(self, group: str, quantity: str = "percent") -> np.ndarray:
        """Per load (n_load,): the row holds no value at all, no point saturated, and at
        least one complete run whose value is undefined: :meth:`drop_below` is NaN there for
        no reason of passing, and the level is not met."""
        g = self.group_index(group)
        values, saturated = self.quantity(quantity)[g], self.saturated[g]
        return ~np.isfinite(values).any(axis=1) & ~saturated.any(axis=1) & self.undefined(quantity)[g].any(axis=1)

    def group_index(self, group: str) -> int:
        """Index of design ``group`` in :attr:`groups`."""
        try:
            return self.groups.index(group)
        except ValueError:
            raise KeyError(f"design {group!r} is not on the map; designs: {list(self.groups)}") from None

    def quantity(self, name: str) -> np.ndarray:
        """A (groups, n_load, n_speed) array by name (a copy).

        ``"percent"`` (%), ``"order:<label>"`` (order-wise %, e.g. ``"order:1"``; the label
        may also be given as a number, ``"order:1.0"``), ``"swing_ratio"`` [-],
        ``"max_swing"`` (rad), ``"max_swing_deg"`` (deg), ``"max_friction_use"`` [-],
        ``"min_normal_force"`` or ``"min_normal_force_n"`` (N), ``"saturated"`` (1.0 or 0.0),
        ``"impacts"`` [-], ``"impacts_per_s"`` (1/s), ``"max_impact_velocity"`` or
        ``"max_impact_velocity_m_s"`` (m/s) over the analysis window.
        """
        if name.startswith("order:"):
            label = name.split(":", 1)[1].strip()
            if label in self.orderwise:
                return self.orderwise[label].copy()
            try:
                wanted = float(label)
                for key, value in self.orderwise.items():
                    if abs(float(key) - wanted) < 1e-9:
                        return value.copy()
            except ValueError:
                pass
            raise KeyError(f"order {label!r} is not on the map; orders: {list(self.orderwise)}")
        if name in ("percent", "max_swing", "max_friction_use", "min_normal_force"):
            return getattr(self, name).copy()
        if name == "min_normal_force_n":
            return self.min_normal_force.copy()
        if name == "max_swing_deg":
            return self.max_swing * RAD_TO_DEG
        if name == "swing_ratio":
            return self.swing_ratio
        if name == "saturated":
            return self.saturated.astype(float)
        if name in ("impacts", "impacts_per_s", "max_impact_velocity_m_s"):
            return getattr(self, name).copy()
        if name == "max_impact_velocity":
            return self.max_impact_velocity_m_s.copy()
        raise KeyError(f"unknown operating-map quantity {name!r}; expected 'percent', 'order:<label>' "
                       f"(orders {list(self.orderwise)}), 'swing_ratio', 'max_swing', 'max_swing_deg', "
                       "'max_friction_use', 'min_normal_force', 'saturated', 'impacts', 'impacts_per_s' or "
                       "'max_impact_velocity'")

    def drop_below(self, group: str, level: float = 80.0, quantity: str = "percent") -> np.ndarray:
        """Per load: the speed (rpm) below which ``quantity`` of design ``group`` is under
        ``level``.

        On each load row the highest grid speed whose point is *below* is found (a point is
        below when its value is under ``level``, NaN, or the point is saturated); the crossing
        is the linear interpolation of the quantity between that speed and the next one,
        where the quantity reaches ``level``. When the point below is NaN or saturated (no
        value to interpolate), the next grid speed is returned: the lowest speed known to be
        at or above the level.

        Conventions: NaN when the row never drops below (every point at or above the level)
        or holds no data at all (every value NaN and no point saturated: :meth:`row_undefined`
        tells a row of undefined values, which does not pass, from one never below); ``+inf``
        when the point at the highest grid speed is below (no crossing inside the grid: the
        speed below which it is under the level lies above the map). An undefined point
        (:meth:`undefined`) counts as below.

        Returns
        -------
        ndarray, shape (n_load,)
            rpm.
        """
        g = self.group_index(group)
        values = self.quantity(quantity)[g]
        saturated = self.saturated[g]
        speed = self.speed_rpm
        out = np.full(len(self.load), np.nan)
        for i in range(len(self.load)):
            v, sat = values[i], saturated[i]
            known = np.isfinite(v) & ~sat
            if not known.any() and not sat.any():
                continue  # no data on this row
            with np.errstate(invalid="ignore"):
                below = ~(known & (v >= level))
            if not below.any():
                continue
            j = int(np.flatnonzero(below)[-1])
            if j == len(speed) - 1:
                out[i] = math.inf
            elif known[j]:
                out[i] = speed[j] + (level - v[j]) / (v[j + 1] - v[j]) * (speed[j + 1] - speed[j])
            else:
                out[i] = speed[j + 1]
        return out

    def saturation_speed(self, group: str) -> np.ndarray:
        """Per load: the highest grid speed (rpm) at which design ``group`` is saturated
        (:attr:`saturated`); NaN where it never is. Shape (n_load,)."""
        saturated = self.saturated[self.group_index(group)]
        return np.array([self.speed_rpm[row].max() if row.any() else np.nan for row in saturated])

    # -- output --------------------------------------------------------------------------
    def to_rows(self) -> list[dict[str, Any]]:
        """One row per (group, load, speed), in that order, in the form :meth:`from_rows`
        reads (missing points included, status ``"missing"``): the round trip restores the map."""
        rows = []
        for g, group in enumerate(self.groups):
            limit = float(self.swing_limit[g])
            for i, frac in enumerate(self.load.tolist()):
                for j, speed in enumerate(self.speed_rpm.tolist()):
                    at = (g, i, j)
                    rows.append({
                        "group": group, "speed_rpm": speed, "load": frac, "status": str(self.status[at]),
                        "percent": float(self.percent[at]),
                        "orderwise_percent": {label: float(v[at]) for label, v in self.orderwise.items()},
                        "max_swing": float(self.max_swing[at]),
                        "swing_limit": limit if math.isfinite(limit) else None,
                        "max_friction_use": float(self.max_friction_use[at]),
                        "min_normal_force_n": float(self.min_normal_force[at]),
                        "percent_reason": str(self.percent_reason[at]) or None,
                        "mean_speed_rpm": float(self.mean_speed_rpm[at]),
                        "speed_departure": float(self.speed_departure[at]),
                        "orders_in": str(self.orders_in[at]) or None,
                        **{name: float(getattr(self, name)[at]) for name in _RATTLE_ARRAYS},
                    })
        return rows

    @property
    def has_rattle(self) -> bool:
        """Whether any point's rattle is known (:attr:`impacts` finite somewhere)."""
        return bool(np.isfinite(self.impacts).any())

    def csv_header(self) -> list[str]:
        """Columns of :meth:`to_csv` (the rattle columns when :attr:`has_rattle`)."""
        return ["group", "speed_rpm", "load", "status", "saturated", "percent",
                *[f"order_{label}_percent" for label in self.orderwise], "max_swing_rad", "swing_limit_rad",
                "swing_ratio", "max_friction_use", "min_normal_force_n", "percent_reason", "mean_speed_rpm",
                "speed_departure", "orders_in", *(_RATTLE_ARRAYS if self.has_rattle else ())]

    def to_csv(self, path: str | Path) -> Path:
        """Write one row per (group, load, speed) (columns :meth:`csv_header`), atomically.

        Numbers are written exactly (shortest round-trip form); an empty cell is NaN (not
        computed, or no limit); ``saturated`` is ``true``/``false``; ``swing_ratio`` and
        ``saturated`` are derived (:attr:`swing_ratio`, :attr:`saturated`);
        ``percent_reason`` says why a complete run's %Att is undefined (empty otherwise). A
        saturated point's ``max_swing_rad`` is the largest swing of its run up to the stop.
        ``mean_speed_rpm`` (rpm), ``speed_departure`` [-] and ``orders_in`` (``time`` or
        ``angle``) are the run's own (:attr:`mean_speed_rpm`, :attr:`speed_departure`,
        :attr:`orders_in`), empty where the run did not complete. ``impacts`` [-],
        ``impacts_per_s`` (1/s) and ``max_impact_velocity_m_s`` (m/s), written when some
        point's rattle is known (:attr:`has_rattle`), are the rattle over the analysis window,
        empty where not known (and the velocity where nothing struck)."""
        def cell(value: float) -> str:
            return repr(float(value)) if not math.isnan(value) else ""

        ratio, saturated = self.swing_ratio, self.saturated
        rattle = _RATTLE_ARRAYS if self.has_rattle else ()
        path = Path(path)
        with atomic_open(path, "w") as fh:
            writer = csv.writer(fh, lineterminator="\n")
            writer.writerow(self.csv_header())
            for g, group in enumerate(self.groups):
                for i, frac in enumerate(self.load):
                    for j, speed in enumerate(self.speed_rpm):
                        at = (g, i, j)
                        writer.writerow([
                            group, cell(speed), cell(frac), str(self.status[at]),
                            "true" if saturated[at] else "false", cell(self.percent[at]),
                            *[cell(v[at]) for v in self.orderwise.values()], cell(self.max_swing[at]),
                            cell(self.swing_limit[g]), cell(ratio[at]), cell(self.max_friction_use[at]),
                            cell(self.min_normal_force[at]), str(self.percent_reason[at]),
                            cell(self.mean_speed_rpm[at]), cell(self.speed_departure[at]), str(self.orders_in[at]),
                            *[cell(getattr(self, name)[at]) for name in rattle]])
        return path

    def summary_table(self, level: float = 80.0, quantity: str = "percent") -> str:
        """Markdown table: per design and load, the speed below which ``quantity`` is under
        ``level`` (:meth:`drop_below`) and the highest saturated speed
        (:meth:`saturation_speed`), with the point counts; conventions in a note below it."""
        unit = " %" if is_percent(quantity) else ""
        name = "%Att" if quantity == "percent" else quantity
        top = f"{self.speed_rpm[-1]:g}"
        lines = [f"| design | load [%] | {name} < {level:g}{unit} below [rpm] | highest saturated speed [rpm] | "
                 "points complete / saturated / failed / missing |",
                 "|---|---|---|---|---|"]
        status = self.status
        for g, group in enumerate(self.groups):
            drop, sat = self.drop_below(group, level, quantity), self.saturation_speed(group)
            values = self.quantity(quantity)[g]
            undefined_rows = self.row_undefined(group, quantity)
            reasons = self.percent_reason[g]
            for i, frac in enumerate(self.load):
                has_data = bool(np.isfinite(values[i]).any() or self.saturated[g, i].any())
                if undefined_rows[i]:
                    why = "; ".join(sorted({str(r) for r in reasons[i] if str(r)})) or "the value is NaN"
                    drop_text = f"undefined ({why})"
                elif not has_data:
                    drop_text = "no data"
                elif math.isnan(drop[i]):
                    drop_text = "never (on the grid)"
                elif math.isinf(drop[i]):
                    drop_text = f"> {top} (below at the top speed)"
                else:
                    drop_text = f"{drop[i]:.0f}"
                sat_text = "none" if math.isnan(sat[i]) else f"{sat[i]:g}"
                counts = " / ".join(str(int(np.sum(status[g, i] == s))) for s in STATUSES)
                lines.append(f"| {group} | {100 * frac:g} | {drop_text} | {sat_text} | {counts} |")
        lines.append("")
        span = f"{self.speed_rpm[0]:g}–{top}" if len(self.speed_rpm) > 1 else top
        lines.append(f"Speeds {span} rpm. The drop-below speed is interpolated linearly "
                     f"between the grid speeds around the highest speed where {name} is under {level:g}{unit}; "
                     "a saturated, undefined or uncomputed point counts as under the level.")
        return "\n".join(lines)

    def plot(self, quantity: str = "percent", *, levels: Any = None, threshold: float | None = 80.0,
             axes: Any = None, **kwargs: Any) -> Any:
        """Contour maps of ``quantity``, one panel per design side by side, with the
        ``threshold`` contour and the saturation boundary; see
        :func:`cpva_mbs.plots.operating_map.plot_operating_map`. Returns the Figure."""
        from cpva_mbs.plots.operating_map import plot_operating_map  # lazy: plots/ sits above analysis/

        return plot_operating_map(self, quantity, levels=levels, threshold=threshold, axes=axes, **kwargs)
