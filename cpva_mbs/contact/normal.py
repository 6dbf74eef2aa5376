"""Normal contact force of the roller-in-slot contact (paper eq. 1, Choi et al. 2013).

.. math::

    F_n = k\\,\\delta^{m_1} + c\\,\\operatorname{sgn}(\\dot\\delta)\\,|\\dot\\delta|^{m_2}\\,\\delta^{m_3}
    \\quad (\\delta > 0), \\qquad F_n = 0 \\quad (\\delta \\le 0),

clamped at ``F_n >= 0``: a fast separation (``delta_dot < 0``) can make the damping term larger
than the elastic one, but a contact cannot pull, so the force is cut at zero.

Units (SI throughout): penetration ``delta`` in m, penetration rate ``delta_dot`` in m/s,
force in N, stiffness ``k`` in N/m^m1, damping ``c`` in N s^m2 / m^(m2+m3).

The paper states its values with lengths in mm (docs/theory.md §1): ``k = 240 000 N/mm^1.08`` and
``c = 1 "N s/mm"`` with ``m2 = 1, m3 = 2`` -- the latter really is N s/mm^3. For a term
``X * (length)^a`` evaluated with lengths in mm, ``X_SI = X_mm * 1000^a`` (time stays in s), so
``k_SI = k_mm * 1000^m1 = 4.17e8 N/m^1.08`` and ``c_SI = c_mm * 1000^(m2+m3) = 1e9 N s/m^3``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = [
    "ContactParameters",
    "normal_force",
    "static_penetration",
    "linearized_stiffness",
    "MM_PER_M",
]

MM_PER_M = 1000.0
"""Millimetres per metre; the scale of the paper's unit system."""


@dataclass(frozen=True)
class ContactParameters:
    """Parameters of the normal contact law ``F = k d^m1 + c sgn(d') |d'|^m2 d^m3`` (SI).

    Parameters
    ----------
    stiffness : float
        ``k``, N/m^m1 (``exponent`` is m1). > 0.
    exponent : float
        ``m1``, stiffness exponent, dimensionless. > 0 (1.5 Hertz point, ~1.1 line contact).
    damping : float
        ``c``, N s^m2 / m^(m2+m3). >= 0.
    damping_exponent : float
        ``m2``, exponent of the penetration rate, dimensionless. >= 0.
    indentation_exponent : float
        ``m3``, exponent of the penetration in the damping term, dimensionless. >= 0; with
        ``m3 > 0`` the damping force vanishes continuously at first contact, ``m3 = 0`` (plain
        Kelvin-Voigt) makes it jump on at impact.

    Notes
    -----
    Instances validate themselves on construction (:meth:`validate`).
    """

    stiffness: float
    exponent: float
    damping: float = 0.0
    damping_exponent: float = 1.0
    indentation_exponent: float = 2.0

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> "ContactParameters":
        """Check ranges; return ``self``.

        Raises
        ------
        ValueError
            If a value is not finite or out of range (see the class docstring).
        """
        values = {
            "stiffness": self.stiffness,
            "exponent": self.exponent,
            "damping": self.damping,
            "damping_exponent": self.damping_exponent,
            "indentation_exponent": self.indentation_exponent,
        }
        for name, value in values.items():
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"ContactParameters.{name} must be a finite number, got {value!r}")
        if self.stiffness <= 0.0:
            raise ValueError(f"ContactParameters.stiffness must be > 0 N/m^m1, got {self.stiffness}")
        if self.exponent <= 0.0:
            raise ValueError(f"ContactParameters.exponent (m1) must be > 0, got {self.exponent}")
        if self.damping < 0.0:
            raise ValueError(f"ContactParameters.damping must be >= 0, got {self.damping}")
        if self.damping_exponent < 0.0:
            raise ValueError(
                f"ContactParameters.damping_exponent (m2) must be >= 0, got {self.damping_exponent}"
            )
        if self.indentation_exponent < 0.0:
            raise ValueError(
                "ContactParameters.indentation_exponent (m3) must be >= 0, "
                f"got {self.indentation_exponent}"
            )
        return self

    @classmethod
    def from_paper_units(
        cls,
        stiffness_mm: float,
        exponent: float,
        damping_mm: float = 0.0,
        damping_exponent: float = 1.0,
        indentation_exponent: float = 2.0,
    ) -> "ContactParameters":
        """Convert a contact law stated with lengths in mm (force N, time s) to SI.

        Parameters
        ----------
        stiffness_mm : float
            ``k`` in N/mm^m1.
        exponent : float
            ``m1``.
        damping_mm : float
            ``c`` in N s^m2 / mm^(m2+m3) (the paper labels it "N s/mm").
        damping_exponent, indentation_exponent : float
            ``m2``, ``m3``.

        Returns
        -------
        ContactParameters
            With ``k_SI = k_mm * 1000^m1`` (N/m^m1) and ``c_SI = c_mm * 1000^(m2+m3)``
            (N s^m2/m^(m2+m3)): ``delta_mm = 1000 delta_m`` and ``delta_dot_mm/s = 1000
            delta_dot_m/s``, so each length power ``a`` carries a factor ``1000^a``.
        """
        return cls(
            stiffness=stiffness_mm * MM_PER_M**exponent,
            exponent=exponent,
            damping=damping_mm * MM_PER_M ** (damping_exponent + indentation_exponent),
            damping_exponent=damping_exponent,
            indentation_exponent=indentation_exponent,
        )

    @classmethod
    def paper(cls) -> "ContactParameters":
        """The paper's Table 3 values in SI.

        ``k = 240 000 N/mm^1.08 -> 4.171e8 N/m^1.08``, ``m1 = 1.08``,
        ``c = 1 N s/mm^3 -> 1e9 N s/m^3``, ``m2 = 1``, ``m3 = 2``.
        """
        return cls.from_paper_units(240_000.0, 1.08, 1.0, 1.0, 2.0)

    def to_paper_units(self) -> tuple[float, float]:
        """``(k in N/mm^m1, c in N s^m2/mm^(m2+m3))`` -- for reports against the paper."""
        return (
            self.stiffness / MM_PER_M**self.exponent,
            self.damping / MM_PER_M ** (self.damping_exponent + self.indentation_exponent),
        )


def normal_force(xm, delta, delta_dot, p: ContactParameters):
    """Normal contact force, N (kernel: NumPy or symbolic backend).

    Parameters
    ----------
    xm : namespace
        Math backend (:data:`cpva_mbs.core.xmath.NUMPY` or the symbolic one).
    delta : float or expression
        Penetration, m; ``<= 0`` means separated.
    delta_dot : float or expression
        Penetration rate d(delta)/dt, m/s; > 0 while approaching.
    p : ContactParameters
        SI parameters.

    Returns
    -------
    float or expression
        ``max(0, k d^m1 + c sgn(d') |d'|^m2 d^m3)`` for ``d > 0``, else 0; N, never negative.
    """
    # Clamp before the powers: where() evaluates both branches and d^m with d < 0 is NaN.
    dp = xm.maximum(delta, xm.real(0.0))
    elastic = p.stiffness * dp**p.exponent
    if p.damping == 0.0:
        force = elastic
    else:
        if p.damping_exponent == 1.0:
            rate = delta_dot  # sgn(x)|x|^1 == x; saves two nodes per call
        else:
            rate = xm.sign(delta_dot) * xm.abs(delta_dot) ** p.damping_exponent
        # dp * dp for the paper's m3 = 2: the recorded expression is evaluated at every use
        # (no subexpression sharing), and a product is cheaper than pow (same value).
        indentation = dp * dp if p.indentation_exponent == 2.0 else dp**p.indentation_exponent
        force = elastic + p.damping * rate * indentation
    # No pulling: a separating contact with strong damping must not attract.
    force = xm.maximum(force, xm.real(0.0))
    return xm.where(delta > 0.0, force, xm.real(0.0))


def static_penetration(force: float, p: ContactParameters) -> float:
    """Penetration that carries a static load, m: ``(F/k)^(1/m1)`` (plain float helper).

    Parameters
    ----------
    force : float
        Normal load, N (>= 0).
    p : ContactParameters
    """
    if force < 0.0:
        raise ValueError(f"static_penetration needs force >= 0 N, got {force}")
    return (force / p.stiffness) ** (1.0 / p.exponent)


def linearized_stiffness(force: float, p: ContactParameters) -> float:
    """Tangent stiffness dF/d(delta) at a static load, N/m: ``m1 k d^(m1-1)``.

    Useful for contact frequencies ``sqrt(k_lin/m)`` and time-step choices.

    Parameters
    ----------
    force : float
        Normal load, N (> 0).
    p : ContactParameters
    """
    if force <= 0.0:
        raise ValueError(f"linearized_stiffness needs force > 0 N, got {force}")
    delta = static_penetration(force, p)
    return p.exponent * force / delta
