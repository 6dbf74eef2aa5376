"""Elastic end stops on a pendulum's swing coordinate: where they sit, their normal-force law,
and the force kernel and contact signals of a stop (docs/theory.md §12).

A stop acts on the swing coordinate s (rad) of a point-mass or trapezoidal pendulum. Beyond
a stop the point of the pendulum at ``contact_radius`` r_c (m) from the coordinate's axis
penetrates it by

.. math::

    d = r_c \\max(s - s_{hi},\\; s_{lo} - s) \\quad (> 0 \\text{ in contact}), \\qquad
    \\dot d = \\pm r_c \\dot s,

and the contact law (:func:`cpva_mbs.contact.normal.normal_force`, the Choi law
``F = k d^m1 + c sgn(d') |d'|^m2 d^m3``, clamped at ``F >= 0``) pushes it back with the
generalised force ``Q_s = -+ r_c F`` (N m). The pendulum then strikes the stop as a body of
effective mass ``I / r_c^2`` (I: its inertia on s, kg m^2) strikes a wall
(:func:`cpva_mbs.contact.impact.impact_response`). Out of contact ``-d`` is the gap to the
nearer stop (m).

Two laws:

* ``"choi"``: the Choi law with the package's steel contact values by default, those of the
  roller end caps (:meth:`ContactParameters.paper`);
* ``"elastomer"``: the Hunt-Crossley law ``F = k d^n (1 + chi d')`` of a rubber or
  polyurethane bumper, i.e. the Choi law with ``m1 = m3 = n``, ``m2 = 1`` and ``c = chi k``.
  The file gives the restitution e at the impact speed ``v_ref``; ``chi = a(e) / v_ref`` with
  ``a(e)`` from the law's exact restitution (:func:`elastomer_damping_factor`), so a strike at
  ``v_ref`` restitutes e for every 0 < e <= 1, every k, n and mass.

Kernels take a math backend ``xm`` (:mod:`cpva_mbs.core.xmath`): they run on NumPy and Python
floats and record as Exudyn expressions. SI units (rad, m, s, N).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable

from cpva_mbs.contact.normal import ContactParameters, normal_force
from cpva_mbs.contact.states import IMPACT
from cpva_mbs.core.errors import ModelError

if TYPE_CHECKING:
    from cpva_mbs.model.reader import Section

__all__ = ["LAWS", "STEPS_PER_CONTACT_PERIOD", "REFERENCE_SPEED", "SIGNALS", "EndStops", "elastomer_contact",
           "elastomer_damping_factor", "read_stops", "stop_quantities", "stop_force", "stop_kernels", "contact_step", "effective_mass"]

LAWS = ("choi", "elastomer")
"""The ``law`` names a ``stops`` table accepts."""

SIGNALS = ("cap_force", "cap_penetration", "cap_penetration_rate", "contact_state")
"""Signals of a stop, stored as ``<pendulum>.stop.<signal>``: the names of a roller's end cap
(:mod:`cpva_mbs.analysis.contact_events` reads a stop as one): contact force (N, >= 0),
penetration (m, > 0 in contact, minus the gap to the nearer stop outside), its rate (m/s, > 0
approaching) and the contact state (:data:`cpva_mbs.contact.states.IMPACT` in contact, 0
outside)."""

STEPS_PER_CONTACT_PERIOD = 32
"""Fixed steps per period of the stop's contact mode (:func:`contact_step`): a strike lasts
about half that period, ~16 steps. Measured with RK67 on a point-mass strike at 1 m/s on the
steel law (tests/validation/test_stops_impact.py), over the phases of the step grid against
the strike: restitution within 5.6e-4 and peak force within 0.03 % of
:func:`~cpva_mbs.contact.impact.impact_response`, and both change by < 0.1 % when the step is
halved. At 16 steps they are within 1.6e-3 and 0.15 % (the law's d^1.08 is not twice
differentiable at first contact, which costs the integrator its order in the step of the
onset); at 64 within 6e-5 and 0.008 %."""

REFERENCE_SPEED = 1.0
"""Impact speed at the contact point (m/s) at which :func:`contact_step` linearises the law. A
hardening law (m1 > 1) gives faster strikes shorter contacts: by the factor
``(v / v_ref)^(-(m1 - 1)/(m1 + 1))``, 8 % at ten times the speed on the steel law (m1 = 1.08)."""

DEFAULT_MAX_PENETRATION = 0.1
"""Default ``max_penetration`` as a fraction of ``contact_radius``: a stop deflected by a tenth
of its radius (5.7 deg of swing) stops nothing, the run fails instead."""


def _restitution_gap(a: float, restitution: float) -> float:
    """``(a (1 + e) - ln(1 + a) + ln(1 - a e)) / a^2`` (dimensionless): zero where a strike of
    damping factor ``a = chi v`` restitutes e, > 0 below that a, -> -inf as ``a -> 1/e``.

    The power series ``sum_{k>=2} ((-1)^k - e^k) a^(k-2) / k`` for ``a < 1/2`` (the closed
    form cancels there to ``(1 - e^2)/2``); the closed form above it."""
    e = restitution
    if a < 0.5:
        total, power = 0.0, 1.0
        for k in range(2, 64):  # terms below 2^-61 of the first
            total += ((-1.0) ** k - e**k) * power / k
            power *= a
        return total
    return (a * (1.0 + e) - math.log1p(a) + math.log1p(-a * e)) / (a * a)


def elastomer_damping_factor(restitution: float) -> float:
    """The damping factor ``a = chi v`` (dimensionless) at which a strike at speed v on the
    Hunt-Crossley law ``F = k d^n (1 + chi d')`` restitutes ``restitution``.

    Parameters
    ----------
    restitution : float
        e, in (0, 1].

    Returns
    -------
    float
        a >= 0 (0 for e = 1), with ``chi = a / v`` (s/m).

    Notes
    -----
    The impact ``m d'' = -k d^n (1 + chi d')`` keeps ``m Phi(d') + k d^(n+1)/(n+1)`` with
    ``Phi(u) = u/chi - ln(1 + chi u)/chi^2``, and the force stays > 0 in contact (``d' > -1/chi``).
    From ``d = 0, d' = v`` to ``d = 0, d' = -e v`` it gives ``a - ln(1 + a) = -a e - ln(1 - a e)``
    exactly, whatever k, n and m: e depends on ``chi v`` alone. Its root in ``(0, 1/e)`` is
    found by bisection to machine precision. Near e = 1, ``a = 3 (1 - e^2)/4`` to first order
    (Lankarani and Nikravesh); at e = 0.5 that estimate restitutes 0.725.

    Raises
    ------
    ValueError
        ``restitution`` not in (0, 1].
    """
    from scipy.optimize import brentq

    e = float(restitution)
    if not 0.0 < e <= 1.0:
        raise ValueError(f"restitution must be in (0, 1], got {restitution!r}")
    if e == 1.0:
        return 0.0
    upper = (1.0 - 2.0**-52) / e
    if _restitution_gap(upper, e) >= 0.0:  # e so small that a = 1/e to double precision
        return upper
    return float(brentq(_restitution_gap, 0.0, upper, args=(e,), xtol=1e-300, rtol=4.0 * 2.0**-52, maxiter=400))


def elastomer_contact(stiffness: float, exponent: float, restitution: float,
                      reference_speed: float) -> ContactParameters:
    """The Hunt-Crossley law of an elastomer stop as :class:`ContactParameters`: a strike at
    ``reference_speed`` restitutes ``restitution``.

    Parameters
    ----------
    stiffness : float
        k, N/m^n.
    exponent : float
        n (1: linear, 1.5: Hertzian), dimensionless.
    restitution : float
        e at ``reference_speed``, in (0, 1].
    reference_speed : float
        v_ref, m/s.

    Returns
    -------
    ContactParameters
        ``k``, ``m1 = n``, ``c = a(e) k / v_ref`` (N s/m^(1+n); a from
        :func:`elastomer_damping_factor`), ``m2 = 1``, ``m3 = n``.
    """
    damping = elastomer_damping_factor(restitution) * stiffness / reference_speed
    return ContactParameters(stiffness, exponent, damping, 1.0, exponent)


@dataclass(frozen=True)
class EndStops:
    """The two end stops of a pendulum's swing (SI; the swing coordinate in rad).

    Parameters
    ----------
    lower, upper : float
        Stop positions on the swing coordinate, rad, ``lower < 0 < upper``.
    contact_radius : float
        r_c, m: distance of the striking point from the swing coordinate's axis
        (penetration = r_c x the swing beyond the stop).
    contact : ContactParameters
        The normal-force law (SI).
    law : {"choi", "elastomer"}
        How the file states the law (:meth:`to_dict` writes it back so).
    restitution, reference_speed : float or None
        The elastomer's e and v_ref (m/s); None for ``"choi"``.
    max_penetration : float
        m: a penetration beyond it fails the run (the stop is too soft to stop the pendulum).

    Raises
    ------
    ModelError
        A value out of range, ``field`` the ``stops`` table's field name.
    """

    lower: float
    upper: float
    contact_radius: float
    contact: ContactParameters
    law: str = "choi"
    restitution: float | None = None
    reference_speed: float | None = None
    max_penetration: float = math.inf

    def __post_init__(self) -> None:
        for name, field in (("lower", "angles_deg"), ("upper", "angles_deg"), ("contact_radius", "contact_radius"),
                            ("max_penetration", "max_penetration")):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
                raise ModelError(f"expected a number, got {value!r}", field=field)
        if not (math.isfinite(self.lower) and math.isfinite(self.upper) and self.lower < 0.0 < self.upper):
            raise ModelError(f"expected [lower, upper] with lower < 0 < upper, got "
                             f"[{math.degrees(self.lower):.6g}, {math.degrees(self.upper):.6g}] deg", field="angles_deg")
        if not (math.isfinite(self.contact_radius) and self.contact_radius > 0.0):
            raise ModelError(f"expected a number > 0 m, got {self.contact_radius!r}", field="contact_radius")
        if not self.max_penetration > 0.0:
            raise ModelError(f"expected a number > 0 m, got {self.max_penetration!r}", field="max_penetration")
        if not isinstance(self.contact, ContactParameters):
            raise ModelError(f"expected a ContactParameters, got {self.contact!r}", field="contact")
        if self.law not in LAWS:
            raise ModelError(f"expected one of {', '.join(repr(x) for x in LAWS)}, got {self.law!r}", field="law")

    @property
    def middle(self) -> float:
        """Midway between the stops, rad: the upper stop is the nearer one above it."""
        return 0.5 * (self.lower + self.upper)

    def to_dict(self, degrees: Callable[[float], float] = math.degrees) -> dict[str, Any]:
        """The ``stops`` table (model-file fields: angles in deg by ``degrees``, the rest SI)
        that :func:`read_stops` reads back into equal stops (with
        :func:`cpva_mbs.model.checks.to_degrees`, which ``math.radians`` inverts exactly)."""
        c = self.contact
        out: dict[str, Any] = {"angles_deg": [degrees(self.lower), degrees(self.upper)],
                               "contact_radius": self.contact_radius, "law": self.law}
        if self.law == "elastomer":
            out.update(stiffness=c.stiffness, exponent=c.exponent, restitution=self.restitution,
                       reference_speed=self.reference_speed)
        else:
            out.update(stiffness=c.stiffness, exponent=c.exponent, damping=c.damping,
                       damping_exponent=c.damping_exponent, indentation_exponent=c.indentation_exponent)
        if math.isfinite(self.max_penetration):
            out["max_penetration"] = self.max_penetration
        return out


def read_stops(sec: "Section", default_angles: tuple[float, float] | None, default_radius: float,
               why_angles: str = "") -> EndStops | None:
    """The group's optional ``stops`` sub-table (None without it).

    Parameters
    ----------
    sec : cpva_mbs.model.reader.Section
        The ``[[absorbers]]`` table being read.
    default_angles : (float, float) or None
        Stop positions (rad) when ``angles_deg`` is not given; None: ``angles_deg`` is required.
    default_radius : float
        ``contact_radius`` (m) when not given.
    why_angles : str
        Why ``angles_deg`` is required (appended to the missing-field message).

    Raises
    ------
    ModelError
        An invalid field, named by its dotted path (``absorbers[0].stops.law``).
    """
    s = sec.section("stops", required=False)
    if s is None:
        return None
    if default_angles is None and not s.has("angles_deg"):
        raise s.error("angles_deg", "missing required field: give the stops as [lower, upper] swing angles in deg"
                      + (f" ({why_angles})" if why_angles else ""))
    if s.has("angles_deg"):
        lo_deg, hi_deg = s.numbers("angles_deg", length=2, unit="deg")
        if not lo_deg < 0.0 < hi_deg:
            raise s.error("angles_deg", f"expected [lower, upper] with lower < 0 < upper deg, got [{lo_deg}, {hi_deg}]")
        lower, upper = math.radians(lo_deg), math.radians(hi_deg)
    else:
        lower, upper = default_angles
    radius = s.number("contact_radius", default_radius, positive=True, unit="m")
    law = s.string("law", "choi", choices=LAWS)
    restitution = reference_speed = None
    if law == "choi":
        p = ContactParameters.paper()
        contact = ContactParameters(
            stiffness=s.number("stiffness", p.stiffness, positive=True, unit="N/m^exponent"),
            exponent=s.number("exponent", p.exponent, positive=True),
            damping=s.number("damping", p.damping, nonnegative=True, unit="N s^m2/m^(m2+m3)"),
            damping_exponent=s.number("damping_exponent", p.damping_exponent, positive=True),
            indentation_exponent=s.number("indentation_exponent", p.indentation_exponent, nonnegative=True),
        )
    else:
        stiffness = s.number("stiffness", positive=True, unit="N/m^exponent")
        exponent = s.number("exponent", 1.0, positive=True)
        restitution = s.number("restitution", positive=True, maximum=1.0)
        reference_speed = s.number("reference_speed", 1.0, positive=True, unit="m/s")
        contact = elastomer_contact(stiffness, exponent, restitution, reference_speed)
    max_penetration = s.number("max_penetration", DEFAULT_MAX_PENETRATION * radius, positive=True, unit="m")
    s.done()
    return s.construct(EndStops, lower, upper, radius, contact, law, restitution, reference_speed, max_penetration)


def stop_quantities(xm, s, s_t, stops: EndStops) -> dict:
    """The stop's signals (:data:`SIGNALS`) and its generalised force at swing ``s`` (rad) and
    rate ``s_t`` (rad/s): ``{"cap_force": N, "cap_penetration": m, "cap_penetration_rate": m/s,
    "contact_state": IMPACT or 0, "torque": N m on s}`` (backend expressions)."""
    r = stops.contact_radius
    upper = s > stops.middle
    penetration = r * xm.where(upper, s - stops.upper, stops.lower - s)
    rate = r * xm.where(upper, s_t, -s_t)
    force = normal_force(xm, penetration, rate, stops.contact)
    return {"cap_force": force, "cap_penetration": penetration, "cap_penetration_rate": rate,
            "contact_state": xm.where(penetration > 0.0, xm.real(float(IMPACT)), xm.real(0.0)),
            "torque": xm.where(upper, -r * force, r * force)}


def stop_force(xm, s, s_t, stops: EndStops):
    """The stops' generalised force on the swing coordinate (N m) at ``s`` (rad), ``s_t``
    (rad/s): ``-r_c F`` beyond the upper stop, ``+r_c F`` beyond the lower one, 0 between."""
    return stop_quantities(xm, s, s_t, stops)["torque"]


def effective_mass(inertia: float, stops: EndStops) -> float:
    """The mass (kg) a stop sees: the pendulum's inertia on its swing coordinate ``inertia``
    (kg m^2; the rotor held) over ``contact_radius^2``."""
    return float(inertia) / stops.contact_radius ** 2


def contact_step(inertia: float, stops: EndStops, steps: int = STEPS_PER_CONTACT_PERIOD,
                 speed: float = REFERENCE_SPEED) -> float:
    """Fixed step (s) that resolves a strike: the period ``2 pi sqrt(m_eff / k_lin)`` of the
    contact mode over ``steps``, with ``m_eff`` the :func:`effective_mass` of a pendulum of
    ``inertia`` (kg m^2) and ``k_lin = m1 k d^(m1 - 1)`` (N/m) the law's tangent stiffness at
    the deepest penetration d of an undamped strike at ``speed`` (m/s,
    :func:`cpva_mbs.contact.impact.undamped_impact`)."""
    from cpva_mbs.contact.impact import undamped_impact

    mass = effective_mass(inertia, stops)
    c = stops.contact
    depth, _, _ = undamped_impact(speed, mass, c)
    k_lin = c.exponent * c.stiffness * depth ** (c.exponent - 1.0)
    return 2.0 * math.pi * math.sqrt(mass / k_lin) / steps


def stop_kernels(stops: EndStops, coordinate: int, scale: float = 1.0):
    """The kernels a morphology adds to its tree for the stops of the pendulum on coordinate
    ``coordinate``: ``(force, signals, check)``.

    * ``force(xm, t, q, q_t) -> [(coordinate, Q)]``: :func:`stop_force` times ``scale`` (the
      real pendula a representative stands for), N m;
    * ``signals``: ``{signal: kernel(xm, t, q, q_t)}`` for each of :data:`SIGNALS`, per real
      pendulum (diagnostics, evaluated on the stored samples);
    * ``check(xm, t, q, q_t)``: penetration minus ``max_penetration`` (m; > 0 fails the run).
    """
    def force(xm, t, q, q_t):
        return [(coordinate, scale * stop_force(xm, q[coordinate], q_t[coordinate], stops))]

    def signal(key):
        return lambda xm, t, q, q_t: stop_quantities(xm, q[coordinate], q_t[coordinate], stops)[key]

    def check(xm, t, q, q_t):
        s = q[coordinate]
        r = stops.contact_radius
        return r * xm.maximum(s - stops.upper, stops.lower - s) - stops.max_penetration

    return force, {key: signal(key) for key in SIGNALS}, check
