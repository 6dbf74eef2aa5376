"""The :class:`Result` data class: a simulation's time histories and metadata, the model it
was simulated from, the accessors that read its channels and pendula, and its export to pandas.
Its file is :mod:`cpva_mbs.run.results.result_io`, its compact form
:mod:`cpva_mbs.run.results.compaction`."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from cpva_mbs.model.labels import Pendulum, pendula
from cpva_mbs.run.results.compaction import SAMPLES_PER_TOP_ORDER, compact_result
from cpva_mbs.run.results.result_io import read_result, stored_model, write_result

if TYPE_CHECKING:
    import pandas

    from cpva_mbs.model.spec import Model


@dataclass
class Result:
    """Time histories of one simulation (SI units).

    Attributes
    ----------
    time : ndarray, shape (n,)
        s.
    q, q_t, q_tt : ndarray, shape (n, m)
        Tree coordinates (rad or m), their rates and accelerations. In a compact result one
        column per channel (NaN where a derivative is not stored).
    coordinate_names : list of str
        Name of each coordinate (the tree link it moves); in a compact result the channel
        names (``meta["history"]["coordinates"]`` keeps the tree's).
    channels : dict
        Named outputs: ``{name: {"terms": [[index, coefficient], ...], "unit": str}}``; an
        output is ``sum(coefficient * q[:, index])`` (and likewise for rates/accelerations).
        A compact result lists the derivatives it stores (``"derivatives": [0, 1, 2]``).
    roles : dict
        Channel names per role, e.g. ``{"swing": ["point_mass[0].0", ...]}``.
    extra : dict of ndarray
        Morphology diagnostics (e.g. contact forces), by name, sampled at ``extra_time``.
    meta : dict
        ``status`` (``"complete"`` or ``"failed"``), ``message``, ``wall_time_s``, ``solver``,
        ``step``, ``model`` (the model's fields, :meth:`Model.to_dict`: the file's record of
        :attr:`model`), ``model_path``, ``title``, versions; ``history`` (``{"kind": "full"}``,
        or for a compact result how it was sampled).
    extra_time : ndarray or None
        Sample times of ``extra`` (s) when they are not ``time``: in a compact result two per
        block, the block's first and last raw sample time, holding the block's minimum and
        maximum in the order they occurred.
    model : Model or None
        The model simulated (with hand-overs between contact models: the one whose layout the
        result has, each such group on its penalty model); :meth:`load` rebuilds it from the
        file's ``meta["model"]``. None for a result built without one. Not written to the file
        as such, not compared, not shown in the repr.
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
    extra_time: np.ndarray | None = None
    model: Model | None = field(default=None, repr=False, compare=False)

    # -- channels ------------------------------------------------------------------------
    def channel(self, name: str, derivative: int = 0) -> np.ndarray:
        """Output ``name``: its value (``derivative=0``), rate (1) or acceleration (2)."""
        try:
            spec = self.channels[name]
        except KeyError:
            raise KeyError(f"no channel {name!r}; available: {sorted(self.channels)}") from None
        stored = spec.get("derivatives")
        if stored is not None and derivative not in stored:
            what = ("value", "rate", "acceleration")[derivative]
            raise ValueError(f"channel {name!r}: its {what} is not stored in this compact result (stored: "
                             f"{', '.join(('value', 'rate', 'acceleration')[d] for d in stored)}); "
                             "simulate with full_history=True (--full-history) to keep it")
        source = (self.q, self.q_t, self.q_tt)[derivative]
        out = np.zeros(len(self.time))
        for index, coefficient in spec["terms"]:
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
        """The label of every pendulum whose swing is stored (``"<morphology>[<group>].<k>"``,
        :mod:`cpva_mbs.model.labels`; a group simulated by one representative stores its
        pendulum 0), in model order."""
        return list(self.roles.get("swing", []))

    @property
    def pendula(self) -> dict[str, Pendulum]:
        """Every pendulum of :attr:`model` by its label (:func:`cpva_mbs.model.labels.pendula`:
        group index, index in the group, the group), in model order, stored or not; empty
        without a model."""
        return pendula(self.model) if self.model is not None else {}

    def pendulum(self, label: str) -> Pendulum:
        """The pendulum of :attr:`model` labelled ``label`` (``"point_mass[0].1"``).

        Raises
        ------
        KeyError
            When :attr:`model` has no pendulum of that label, or the result holds no model.
        """
        found = self.pendula.get(str(label))
        if found is None:
            if self.model is None:
                raise KeyError(f"no pendulum {label!r}: the result holds no model (Result.model is None)")
            raise KeyError(f"no pendulum {label!r} in the result's model; its pendula: {', '.join(self.pendula)}")
        return found

    @property
    def swing(self) -> np.ndarray:
        """Swing angle of every pendulum, shape (n, pendula), rad (morphology's swing
        coordinate: for a point mass the rod angle relative to the rotor)."""
        return self._stack("swing", 0)

    @property
    def swing_rate(self) -> np.ndarray:
        """rad/s, shape (n, pendula) (not stored in a compact result)."""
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

    @property
    def history(self) -> dict:
        """How the histories were sampled: ``{"kind": "full"}`` or, for a compact result,
        ``kind = "compact"`` with ``raw_samples``, ``samples``, ``window_s``,
        ``window_sampling`` (``"band-limited"`` or ``"raw"``), ``samples_per_base_period``,
        ``transient_decimation``, ``extra_block_s``, ``contact_state_changes`` (every roller's
        contact-state changes, see :mod:`cpva_mbs.run.results.compaction`), ``spectrum_difference`` (largest
        difference of its spectral lines from the full result's, relative to the largest
        line) and ``coordinates`` (the tree's coordinate names)."""
        return dict(self.meta.get("history") or {"kind": "full"})

    @property
    def is_compact(self) -> bool:
        return self.history.get("kind") == "compact"

    @property
    def diagnostics_time(self) -> np.ndarray:
        """Sample times of :attr:`extra`, s (:attr:`extra_time`, else :attr:`time`)."""
        return self.time if self.extra_time is None else self.extra_time

    # -- export ----------------------------------------------------------------------------
    def to_pandas(self) -> pandas.DataFrame:
        """The time histories as a :class:`pandas.DataFrame` indexed by time (``time_s``, s).

        Columns, each named with its unit:

        - ``rotor_angle_rad``, ``rotor_speed_rad_s``, ``rotor_acceleration_rad_s2``: the
          absorbers' carrier (rad, rad/s, rad/s^2);
        - per pendulum (:attr:`pendulum_labels`) ``<label>.swing_<unit>`` and
          ``<label>.swing_rate_<unit>_s``, in the unit its swing channel declares
          (``channels[label]["unit"]``, e.g. ``rad``); a compact result stores no swing rate, so
          it has none;
        - every diagnostic of :attr:`extra` sampled at :attr:`time` under its own name, in SI
          units (a full result; a compact one keeps its diagnostics on their own axis,
          :attr:`extra_time`, and has none).

        The values are copies of the result's arrays. pandas is an optional dependency
        (``pip install pandas``).

        Raises
        ------
        ImportError
            When pandas is not installed.
        """
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Result.to_pandas() needs pandas, which is not installed: pip install pandas "
                              "(or pip install 'cpva_mbs[pandas]')") from None
        columns: dict[str, np.ndarray] = {}
        if "rotor" in self.channels:
            for name, derivative in (("rotor_angle_rad", 0), ("rotor_speed_rad_s", 1),
                                     ("rotor_acceleration_rad_s2", 2)):
                if self._stores("rotor", derivative):
                    columns[name] = self.channel("rotor", derivative)
        for label in self.pendulum_labels:
            unit = self.channels[label].get("unit") or "rad"
            columns[f"{label}.swing_{unit}"] = self.channel(label, 0)
            if self._stores(label, 1):
                columns[f"{label}.swing_rate_{unit}_s"] = self.channel(label, 1)
        n = len(self.time)
        if self.extra_time is None or np.array_equal(self.extra_time, self.time):
            for name, values in self.extra.items():
                values = np.asarray(values)
                if values.ndim == 1 and len(values) == n and name not in columns:
                    columns[name] = values
        return pd.DataFrame(columns, index=pd.Index(np.array(self.time, dtype=float), name="time_s"), copy=True)

    def _stores(self, name: str, derivative: int) -> bool:
        """Whether channel ``name``'s ``derivative`` (0 value, 1 rate, 2 acceleration) is stored."""
        stored = self.channels[name].get("derivatives")
        return stored is None or derivative in stored

    # -- compaction ------------------------------------------------------------------------
    def compact(self, *, samples_per_top_order: int = SAMPLES_PER_TOP_ORDER) -> "Result":
        """The compact form of this result (see :mod:`cpva_mbs.run.results.compaction`); ``self``
        if it is compact already, too short, or if its spectrum could not be kept exact (then
        ``meta["history"]["compact_refused"]`` says why).

        Parameters
        ----------
        samples_per_top_order : int
            Samples per period of the band's highest order inside the steady window.
        """
        return compact_result(self, samples_per_top_order=samples_per_top_order)

    # -- persistence -----------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write to ``path`` (``.npz``) atomically: a crash never leaves a half-written file
        (:mod:`cpva_mbs.run.results.result_io`)."""
        return write_result(self, path)

    @classmethod
    def load(cls, path: str | Path) -> "Result":
        """Read a result written by :meth:`save`, with its :attr:`model` rebuilt from the file's
        ``meta["model"]`` (:func:`~cpva_mbs.run.results.result_io.stored_model`)."""
        fields = read_result(path)
        return cls(**fields, model=stored_model(fields["meta"], path))


def load_result(path: str | Path) -> Result:
    """Read a result file (``.npz``) written by :meth:`Result.save`."""
    return Result.load(path)
