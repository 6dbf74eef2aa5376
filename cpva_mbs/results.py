"""Simulation results: arrays plus metadata, saved atomically to ``.npz`` and reloaded."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cpva_mbs.fileio import atomic_savez, json_default

FORMAT_VERSION = 1


@dataclass
class Result:
    """Time histories of one simulation (SI units).

    Attributes
    ----------
    time : ndarray, shape (n,)
        s.
    q, q_t, q_tt : ndarray, shape (n, m)
        Tree coordinates (rad or m), their rates and accelerations.
    coordinate_names : list of str
        Name of each coordinate (the tree link it moves).
    channels : dict
        Named outputs: ``{name: {"terms": [[index, coefficient], ...], "unit": str}}``; an
        output is ``sum(coefficient * q[:, index])`` (and likewise for rates/accelerations).
    roles : dict
        Channel names per role, e.g. ``{"swing": ["point_mass[0].0", ...]}``.
    extra : dict of ndarray
        Morphology diagnostics sampled with ``time`` (e.g. contact forces), by name.
    meta : dict
        ``status`` (``"complete"`` or ``"failed"``), ``message``, ``wall_time_s``, ``solver``,
        ``step``, ``model`` (the model's fields), ``model_path``, ``title``, versions.
    """

    time: np.ndarray
    q: np.ndarray
    q_t: np.ndarray
    q_tt: np.ndarray
    coordinate_names: list[str]
    channels: dict
    roles: dict
    meta: dict
    extra: dict = field(default_factory=dict)

    # -- channels ------------------------------------------------------------------------
    def channel(self, name: str, derivative: int = 0) -> np.ndarray:
        """Output ``name``: its value (``derivative=0``), rate (1) or acceleration (2)."""
        try:
            terms = self.channels[name]["terms"]
        except KeyError:
            raise KeyError(f"no channel {name!r}; available: {sorted(self.channels)}") from None
        source = (self.q, self.q_t, self.q_tt)[derivative]
        out = np.zeros(len(self.time))
        for index, coefficient in terms:
            out = out + coefficient * source[:, int(index)]
        return out

    @property
    def rotor_angle(self) -> np.ndarray:
        """Absolute angle of the absorbers' carrier, rad."""
        return self.channel("rotor", 0)

    @property
    def rotor_speed(self) -> np.ndarray:
        """rad/s."""
        return self.channel("rotor", 1)

    @property
    def rotor_acceleration(self) -> np.ndarray:
        """rad/s^2."""
        return self.channel("rotor", 2)

    @property
    def pendulum_labels(self) -> list[str]:
        """``"<morphology>[<group>].<k>"`` for every pendulum, in model order."""
        return list(self.roles.get("swing", []))

    @property
    def swing(self) -> np.ndarray:
        """Swing angle of every pendulum, shape (n, pendula), rad (morphology's swing
        coordinate: for a point mass the rod angle relative to the rotor)."""
        return self._stack("swing", 0)

    @property
    def swing_rate(self) -> np.ndarray:
        """rad/s, shape (n, pendula)."""
        return self._stack("swing", 1)

    def _stack(self, role: str, derivative: int) -> np.ndarray:
        names = self.roles.get(role, [])
        if not names:
            return np.zeros((len(self.time), 0))
        return np.column_stack([self.channel(n, derivative) for n in names])

    @property
    def ok(self) -> bool:
        return self.meta.get("status") == "complete"

    @property
    def wall_time(self) -> float:
        """Solver wall time, s."""
        return float(self.meta.get("wall_time_s", float("nan")))

    # -- persistence -----------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write to ``path`` (``.npz``) atomically: a crash never leaves a half-written file."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        header = {
            "format_version": FORMAT_VERSION,
            "coordinate_names": self.coordinate_names,
            "channels": self.channels,
            "roles": self.roles,
            "meta": self.meta,
            "extra": sorted(self.extra),
        }
        arrays = {"time": self.time, "q": self.q, "q_t": self.q_t, "q_tt": self.q_tt}
        arrays.update({f"extra__{k}": v for k, v in self.extra.items()})
        return atomic_savez(path, header=np.array(json.dumps(header, default=json_default)), **arrays)

    @classmethod
    def load(cls, path: str | Path) -> "Result":
        """Read a result written by :meth:`save`."""
        with np.load(Path(path), allow_pickle=False) as data:
            header = json.loads(str(data["header"]))
            if header.get("format_version") != FORMAT_VERSION:
                raise ValueError(f"{path}: unsupported result format {header.get('format_version')!r}")
            extra = {k: np.array(data[f"extra__{k}"]) for k in header["extra"]}
            return cls(
                time=np.array(data["time"]),
                q=np.array(data["q"]),
                q_t=np.array(data["q_t"]),
                q_tt=np.array(data["q_tt"]),
                coordinate_names=list(header["coordinate_names"]),
                channels=header["channels"],
                roles=header["roles"],
                meta=header["meta"],
                extra=extra,
            )


def load_result(path: str | Path) -> Result:
    """Read a result file (``.npz``) written by :meth:`Result.save`."""
    return Result.load(path)
