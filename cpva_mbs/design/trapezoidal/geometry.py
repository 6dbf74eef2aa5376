"""What is the mechanism? Geometry, inertia and validation of one T-CPVA, and the paper's rows.

The reconstructed geometry and the conventions are in :mod:`cpva_mbs.design.trapezoidal`.
SI units (m, kg, kg m^2, rad).
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from cpva_mbs.core.errors import ModelError

__all__ = ["TrapezoidGeometry", "paper_table2"]


@dataclass(frozen=True)
class TrapezoidGeometry:
    """Geometry and inertia of one trapezoidal (four-bar) pendulum; validated on construction.

    Parameters
    ----------
    chord_angle : float
        ``Ψ``, full angle subtended at the rotor axis by the fixed pivots A0, B0 (rad), in (0, π).
    link_angle : float
        ``α``, tilt of the links from the y axis in the central pose (rad), ``|α| < π/2``;
        > 0 convergent, < 0 divergent, 0 parallel bifilar.
    mass_offset : float
        ``d``, offset of the centre of mass G from the coupler midpoint, toward the axis (m).
    link_length : float
        ``l'``, length of both links (m), > 0.
    chord_distance : float
        ``r``, distance of the pivot chord A0B0 from the rotor axis (m), > 0.
    mass : float
        ``m_G``, mass of the pendulum body (kg), > 0.
    inertia : float
        ``I_G``, moment of inertia of the body about G (kg m^2), >= 0.
    """

    chord_angle: float
    link_angle: float
    mass_offset: float
    link_length: float
    chord_distance: float
    mass: float
    inertia: float

    def __post_init__(self) -> None:
        self.validate()

    @classmethod
    def from_paper(
        cls,
        chord_angle_deg: float,
        link_angle_deg: float,
        d_mm: float,
        l_mm: float,
        r_mm: float,
        m_kg: float,
        I_kg_mm2: float,
    ) -> "TrapezoidGeometry":
        """Build from the paper's units (Table 2): deg, mm, kg, kg mm^2."""
        return cls(
            chord_angle=math.radians(chord_angle_deg),
            link_angle=math.radians(link_angle_deg),
            mass_offset=d_mm * 1e-3,
            link_length=l_mm * 1e-3,
            chord_distance=r_mm * 1e-3,
            mass=m_kg,
            inertia=I_kg_mm2 * 1e-6,
        )

    def validate(self) -> None:
        """Raise :class:`~cpva_mbs.core.errors.ModelError` (a ``ValueError``) naming the bad field."""
        for name in ("chord_angle", "link_angle", "mass_offset", "link_length",
                     "chord_distance", "mass", "inertia"):
            value = getattr(self, name)
            if not isinstance(value, numbers.Real) or not math.isfinite(value):
                raise ModelError(f"must be a finite number, got {value!r}", field=name)
        if not 0.0 < self.chord_angle < math.pi:
            raise ModelError(
                f"must be in (0, 180) deg, got {math.degrees(self.chord_angle):.6g} deg",
                field="chord_angle")
        if not abs(self.link_angle) < 0.5 * math.pi:
            raise ModelError(
                f"|link_angle| must be < 90 deg, got {math.degrees(self.link_angle):.6g} deg",
                field="link_angle")
        if not self.link_length > 0.0:
            raise ModelError(f"must be > 0 m, got {self.link_length!r}", field="link_length")
        if not self.chord_distance > 0.0:
            raise ModelError(f"must be > 0 m, got {self.chord_distance!r}", field="chord_distance")
        if not self.mass > 0.0:
            raise ModelError(f"must be > 0 kg, got {self.mass!r}", field="mass")
        if not self.inertia >= 0.0:
            raise ModelError(f"must be >= 0 kg m^2, got {self.inertia!r}", field="inertia")
        if not self.coupler_length > 0.0:
            # Convergent links that cross before reaching the coupler: no four-bar exists.
            raise ModelError(
                f"coupler length 2(r tan(Ψ/2) − l' sin α) = {self.coupler_length:.6g} m <= 0: "
                f"links this long (or this convergent) cross; need l' < "
                f"{self.half_chord / math.sin(self.link_angle):.6g} m",
                field="link_length")
        if not self.centre_of_mass[1] > 0.0:
            raise ModelError(
                f"puts G at y = {self.centre_of_mass[1]:.6g} m, on or beyond the rotor axis",
                field="mass_offset")

    # Derived central-pose quantities (m) -------------------------------------------------------
    @property
    def half_chord(self) -> float:
        """``a = r tan(Ψ/2)``, half the pivot distance A0B0 (m)."""
        return self.chord_distance * math.tan(0.5 * self.chord_angle)

    @property
    def coupler_length(self) -> float:
        """``c = |AB| = 2(a − l' sin α)`` (m)."""
        return 2.0 * (self.half_chord - self.link_length * math.sin(self.link_angle))

    @property
    def centre_of_mass(self) -> tuple[float, float]:
        """G in the central pose, ``(0, r + l' cos α − d)`` (m)."""
        return (0.0, self.chord_distance + self.link_length * math.cos(self.link_angle)
                - self.mass_offset)

    @property
    def morphology(self) -> str:
        """``"convergent"``, ``"divergent"`` or ``"parallel"``."""
        if self.link_angle > 0.0:
            return "convergent"
        return "divergent" if self.link_angle < 0.0 else "parallel"


def paper_table2() -> dict[str, TrapezoidGeometry]:
    """The four T-CPVA rows of Table 2 of the paper (keys ``convergent_order1`` ...)."""
    rows = {
        "convergent_order1": (40.0, 10.0, 25.03, 25.41, 72.43, 2.87, 174.43),
        "convergent_order2": (40.0, 10.0, 14.12, 14.34, 81.96, 0.417, 25.34),
        "divergent_order1": (40.0, -10.0, 25.04, 50.85, 46.45, 2.94, 178.78),
        "divergent_order2": (40.0, -10.0, 9.76, 19.83, 75.47, 0.385, 23.43),
    }
    return {k: TrapezoidGeometry.from_paper(*v) for k, v in rows.items()}
