"""Roller pendula on the start-up driveline's DMF secondary with the contact-event model: the
driveline's built tree is one the eliminated ODE takes (every link a root joint on the axis, the
absorbers on one carrier), and a CS roller group (the Cirelli paper's, models/
cirelli_morphologies/cs_conv_order1.toml) runs through the starter's kick on the event model,
its rollers striking their end caps, checked against the penalty model."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import cpva_mbs as cm
from cpva_mbs.components.rotors.driveline import DrivelineRotor
from tests.conftest import MODELS

BASELINE = MODELS / "zeng_dmf_startup" / "startup_baseline.toml"
RPM = math.pi / 30.0
CS = """
[[absorbers]]
morphology = "roller_slot"
count = 2
chord_angle_deg = 40.0
link_angle_deg = 10.0
mass_offset = 0.02503
link_length = 0.02541
chord_distance = 0.07243
mass = 0.35875
inertia = 2.180375e-05
roller_radius = 0.005
roller_mass = 0.00321
slot_clearance = 2e-5
contact_model = "auto"
"""


def _model(tmp_path: Path, end_time: float, absorbers: str = ""):
    """The baseline start-up cut to ``end_time`` s (no phases: the run ends in phase A), with
    ``absorbers`` appended."""
    text = BASELINE.read_text()
    text = "\n".join("" if line.startswith("phases =") else line for line in text.splitlines())
    text = text.replace("end_time = 7.5", f"end_time = {end_time}") + "\n" + absorbers
    path = tmp_path / "driveline_cs.toml"
    path.write_text(text)
    return cm.load_model(path)


def test_the_driveline_declares_contact_events_and_its_tree_is_eligible(tmp_path):
    from cpva_mbs.run.assembly import build_tree
    from cpva_mbs.run.exudyn.reduced import eligible

    assert DrivelineRotor.contact_events
    model = _model(tmp_path, 0.1, CS.replace('"auto"', '"events"'))
    tree = build_tree(model)
    assert tree.event_bodies and eligible(tree, None)
    # every link that is not a pendulum's is a root joint on the axis: the chain's bodies and
    # the governor's virtual coordinates
    pendulum = {i for e in tree.event_bodies for i in e.coordinates}
    assert all(link.parent == -1 and link.joint == "revolute_z" and tuple(link.joint_position) == (0.0, 0.0)
               for i, link in enumerate(tree.links) if i not in pendulum)


def _impacts(result) -> dict[str, np.ndarray]:
    """Start times (s) of every contact of each roller with an end cap (cap force > 0)."""
    time = np.asarray(result.diagnostics_time)
    out = {}
    for name, force in result.extra.items():
        if name.endswith("cap_force"):
            on = np.asarray(force) > 0.0
            out[name] = time[np.flatnonzero(on[1:] & ~on[:-1]) + 1]
    return out


@pytest.mark.exudyn
@pytest.mark.slow  # the penalty model's reference: about 35 s of the run
def test_cs_rollers_ride_the_starter_kick_on_the_event_model_as_on_the_penalty_model(tmp_path):
    """The first 0.1 s of the start (the starter's engagement jerk from rest; the rollers
    strike their end caps at 0.037 s and 0.092 s): the event model (``contact_model =
    "auto"``, handed over to the events at t = 0, where the rolling fails at rest) against the
    penalty model (``event_model = "penalty"``) on the DMF secondary's speed.

    Tolerance: up to the first impact both models roll the same rigid motion; each end-cap
    impact then exchanges at most the pendula's relative angular momentum, reversed,
    2 n m R L |s'| (n pendula of mass m whose centre of mass moves at L s' relative to the
    carrier, at most R = chord_distance + mass_offset + link_length from the axis), with the
    secondary (inertia J_s); the two contact models resolve an impact differently (an
    impulse vs a stiff penalty contact at its own step), so their secondary speeds may differ
    by that much per impact so far: bound = impacts so far x 2 n m R L max|s'| / J_s. Through
    the first impact and its rebound the models agree at least five times better than the
    absorber's own effect on the speed (the same start without it); measured 12 times (0.48 rpm
    against 5.7 rpm). The rebound differs: the penalty model's rollers strike again at 0.072 s,
    the event model's at 0.092 s (their impact laws), and the secondary speeds then differ by up
    to 2.5 rpm, within the bound."""
    events = cm.simulate(_model(tmp_path, 0.1, CS), progress=False)
    penalty = cm.simulate(_model(tmp_path, 0.1, CS.replace('"auto"', '"auto"\nevent_model = "penalty"')),
                          progress=False)
    bare = cm.simulate(_model(tmp_path, 0.1), progress=False)
    for run in (events, penalty):
        assert run.meta["status"] == "complete" and run.time[-1] == pytest.approx(0.1)
    assert events.meta["handovers"][0]["to"] == "events" and penalty.meta["handovers"][0]["to"] == "penalty"
    hits = _impacts(events)
    reference_hits = _impacts(penalty)
    assert hits and set(hits) == set(reference_hits)
    for name, times in hits.items():  # the rollers strike their caps in the kick, in both models
        assert len(times) >= 2 and len(reference_hits[name]) >= 2
        assert times[0] == pytest.approx(reference_hits[name][0], abs=2e-3)
    group = events.meta["model"]["absorbers"][0]
    n, m = group["count"], group["mass"]
    radius = group["chord_distance"] + group["mass_offset"] + group["link_length"]
    t = events.time
    swing_rate = np.gradient(np.asarray(events.swing)[:, 0], t)
    rotor = events.meta["model"]["rotor"]
    secondary = sum(rotor["inertias"][rotor["shaft_stiffness"].index("dmf") + 1:])
    per_impact = 2.0 * n * m * radius * group["link_length"] * np.abs(swing_rate).max() / secondary
    first = min(times[0] for times in hits.values())
    so_far = np.array([max(int(np.sum(times <= x)) for times in hits.values()) for x in t])
    w_events = events.channel("rotor", 1)
    w_penalty = np.interp(t, penalty.time, penalty.channel("rotor", 1))
    difference = np.abs(w_events - w_penalty)
    assert np.all(difference[t < first] < 0.01 * RPM)  # the same rolling motion up to the first impact
    assert np.all(difference <= np.maximum(so_far, 1) * per_impact), (difference.max() / RPM, per_impact / RPM)
    # through the first impact and its rebound (up to either model's second impact: the two
    # impact laws rebound differently, so the second impacts come at different times) the
    # models agree five times better than the pendula's own effect on the speed
    second = min(min(times[1] for times in hits.values()), min(times[1] for times in reference_hits.values()))
    effect = np.abs(w_events - np.interp(t, bare.time, bare.channel("rotor", 1)))
    rebound = t < second
    assert difference[rebound].max() < effect[rebound].max() / 5.0
