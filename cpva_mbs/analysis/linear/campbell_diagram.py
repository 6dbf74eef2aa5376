"""Campbell diagram: natural frequencies of a rotor with pendula over a speed sweep, the
resonance speeds where they cross engine-order lines, and the veerings of adjacent branches.
Speeds in rpm, frequencies in Hz.
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import minimize_scalar

from cpva_mbs.analysis.linear.modes import undamped_frequencies_hz
from cpva_mbs.model.linear import LinearChain, LinearPendulum, LinearRotor, as_pendulum_list, linear_matrices
from cpva_mbs.core.units import RPM_TO_RAD_S

__all__ = ["Campbell", "Crossing", "Veering", "campbell"]


@dataclass(frozen=True)
class Veering:
    """Closest approach of two adjacent (sorted) frequency branches.

    Attributes
    ----------
    lower_mode : int
        Column index of the lower branch (the upper one is ``lower_mode + 1``).
    speed_rpm : float
        Speed of the minimum gap, rpm (refined by a bounded scalar minimisation).
    gap_hz : float
        Minimum gap between the two branches, Hz.
    frequency_hz : float
        Mean of the two branch frequencies there, Hz.
    """

    lower_mode: int
    speed_rpm: float
    gap_hz: float
    frequency_hz: float


@dataclass(frozen=True)
class Crossing:
    """Intersection of a frequency branch with an order line (a resonance speed).

    Attributes
    ----------
    mode : int
        Branch (column) index.
    order : float
        Excitation order.
    speed_rpm : float
        Speed of the crossing (linear interpolation between samples), rpm.
    frequency_hz : float
        Frequency there, ``order * speed_rpm / 60``, Hz.
    """

    mode: int
    order: float
    speed_rpm: float
    frequency_hz: float


@dataclass
class Campbell:
    """Natural frequencies vs mean speed.

    Attributes
    ----------
    speeds_rpm : ndarray, shape (s,)
        Mean speeds, rpm.
    frequencies_hz : ndarray, shape (s, n_dof)
        All undamped natural frequencies per speed, ascending (column 0: the rigid-body
        mode, 0), Hz.
    coupled_hz : ndarray, shape (s, n_rotor + n_groups)
        The branches that involve the rotor, ascending (column 0: rigid-body mode), Hz: those
        of the system with each group of ``count`` identical pendula lumped into one of
        ``count`` times the mass (the groups' symmetric motion).
    pendulum_hz : ndarray, shape (s, sum(count - 1))
        The decoupled branches: each group's ``count - 1`` antisymmetric modes at exactly
        ``n_i Omega`` (the rotor does not move, so the engine torque cannot excite them), Hz.
    orders : tuple of float
        Excitation orders drawn as lines ``order * speed_rpm / 60`` Hz.
    rotor, pendula :
        The inputs (kept to refine veering speeds); ``rotor`` a :class:`LinearRotor` or a
        :class:`LinearChain` (every chain mode is a branch).
    """

    speeds_rpm: np.ndarray
    frequencies_hz: np.ndarray
    coupled_hz: np.ndarray
    pendulum_hz: np.ndarray
    orders: tuple[float, ...]
    rotor: "LinearRotor | LinearChain"
    pendula: list[LinearPendulum]

    def order_line_hz(self, order: float) -> np.ndarray:
        """Excitation frequency of ``order`` at each speed, Hz."""
        return order * self.speeds_rpm / 60.0

    def _freqs_at(self, speed_rpm: float) -> np.ndarray:
        """Coupled branches (Hz) at one speed (rpm)."""
        return undamped_frequencies_hz(*_mk(self.rotor, _lumped(self.pendula), speed_rpm * RPM_TO_RAD_S))

    def veering(self, rel_tol: float = 1e-6) -> list[Veering]:
        """Local minima (inside the sweep) of the gap between adjacent sorted coupled branches
        (``coupled_hz``; the decoupled antisymmetric pendulum branches cross them freely).

        Parameters
        ----------
        rel_tol : float
            Minima whose refined gap is below ``rel_tol`` times the local frequency are true
            crossings of uncoupled branches (e.g. the antisymmetric pendulum modes at exactly
            n Omega, or identical repeated branches) and are not reported, -.

        Returns
        -------
        list of Veering
            Sorted by speed.
        """
        f = self.coupled_hz
        sp = self.speeds_rpm
        out: list[Veering] = []
        for j in range(1, f.shape[1] - 1):  # column 0 is the rigid-body mode
            gap = f[:, j + 1] - f[:, j]
            # branches that do not depend on the speed (a chain's shaft modes) have a gap that
            # varies by round-off only: no minimum there
            noise = 1e-9 * float(np.max(np.abs(f[:, j + 1])))
            for i in range(1, len(sp) - 1):
                if not (gap[i] < gap[i - 1] - noise and gap[i] <= gap[i + 1] + noise):
                    continue

                def g(x: float, j: int = j) -> float:
                    fr = self._freqs_at(x)
                    return fr[j + 1] - fr[j]

                res = minimize_scalar(g, bounds=(sp[i - 1], sp[i + 1]), method="bounded",
                                      options={"xatol": 1e-9 * max(abs(sp[i + 1]), 1.0)})
                x, gmin = (float(res.x), float(res.fun)) if res.fun <= gap[i] else (float(sp[i]), float(gap[i]))
                fr = self._freqs_at(x)
                fm = 0.5 * (fr[j] + fr[j + 1])
                if gmin <= rel_tol * max(fm, 1e-300):
                    continue
                out.append(Veering(j, x, gmin, fm))
        return sorted(out, key=lambda v: v.speed_rpm)

    def crossings(self, order: float) -> list[Crossing]:
        """Resonance speeds: where a non-rigid coupled branch (``coupled_hz``) crosses the
        line ``order * speed / 60`` (Hz), linearly interpolated between samples; a branch that
        coincides with the line over several samples is not a crossing. Crossings with the
        decoupled pendulum branches are not resonances and are not reported.

        Parameters
        ----------
        order : float
            Excitation order, -.

        Returns
        -------
        list of Crossing
            Sorted by speed.
        """
        line = self.order_line_hz(order)
        f = self.coupled_hz
        tol = 1e-9 * max(float(np.max(np.abs(f))), float(np.max(np.abs(line))), 1e-300)
        out: list[Crossing] = []
        for j in range(f.shape[1]):
            if np.all(f[:, j] == 0.0):
                continue  # rigid-body mode
            d = f[:, j] - line
            d = np.where(np.abs(d) <= tol, 0.0, d)
            nz = np.flatnonzero(d)
            for a, b in zip(nz[:-1], nz[1:]):
                if np.sign(d[a]) == np.sign(d[b]):
                    continue
                if b == a + 1:
                    x = self.speeds_rpm[a] - d[a] * (self.speeds_rpm[b] - self.speeds_rpm[a]) / (d[b] - d[a])
                elif b == a + 2:
                    x = self.speeds_rpm[a + 1]  # exact hit on a sample
                else:
                    continue  # coincident with the order line over an interval
                out.append(Crossing(j, float(order), float(x), float(order * x / 60.0)))
        return sorted(out, key=lambda c: c.speed_rpm)

    def plot(self, ax: Any = None, *, show_rigid: bool = False, log: bool | None = None) -> Any:
        """Mode lines, order lines, resonances (circles) and veerings (crosses) vs speed
        (:func:`~cpva_mbs.plots.linear.plot_campbell`); returns the Axes."""
        from cpva_mbs.plots.linear import plot_campbell  # lazy: plots/ sits above analysis/

        return plot_campbell(self, ax, show_rigid=show_rigid, log=log)


def campbell(
    rotor: "LinearRotor | LinearChain",
    pendula: LinearPendulum | Iterable[LinearPendulum] | None,
    speeds_rpm: Sequence[float] | np.ndarray,
    orders: Sequence[float] = (1.0, 2.0, 4.0),
) -> Campbell:
    """Undamped natural frequencies over a speed sweep.

    Parameters
    ----------
    rotor : LinearRotor
    pendula : LinearPendulum, sequence of them, or None
    speeds_rpm : array_like
        Mean speeds, rpm, increasing.
    orders : sequence of float
        Excitation orders for the order lines, -.

    Returns
    -------
    Campbell
    """
    groups = as_pendulum_list(pendula)
    sp = np.asarray(speeds_rpm, dtype=float)
    if sp.ndim != 1 or sp.size < 2 or np.any(np.diff(sp) <= 0):
        raise ValueError("speeds_rpm must be a 1-D increasing array with at least 2 speeds")
    f = np.array([undamped_frequencies_hz(*_mk(rotor, groups, s * RPM_TO_RAD_S)) for s in sp])
    lumped = _lumped(groups)
    fc = np.array([undamped_frequencies_hz(*_mk(rotor, lumped, s * RPM_TO_RAD_S)) for s in sp])
    fp = np.array([[p.tuned_order * s / 60.0 for p in groups for _ in range(int(p.count) - 1)]
                   for s in sp]).reshape(len(sp), -1)
    return Campbell(sp, f, fc, fp, tuple(float(o) for o in orders), rotor, groups)


def _lumped(groups: list[LinearPendulum]) -> list[LinearPendulum]:
    """Each group of ``count`` identical pendula as one pendulum of ``count`` times the mass
    and damping: exactly the groups' symmetric (rotor-coupled) motion."""
    return [p.lumped() for p in groups]


def _mk(rotor: LinearRotor, groups: list[LinearPendulum], speed: float) -> tuple[np.ndarray, np.ndarray]:
    s = linear_matrices(rotor, groups, speed)
    return s.M, s.K
