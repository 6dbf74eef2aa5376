"""Roller pendula on the start-up driveline's DMF secondary with the contact-event model: the
driveline's built tree is one the eliminated ODE takes (every link a root joint on the axis, the
absorbers on one carrier), and a CS roller group (the Cirelli paper's, models/
cirelli_morphologies/cs_conv_order1.toml) runs through the starter's kick on the event model,
its rollers striking their end caps, checked against the penalty model."""
from __future__ import annotations

from pathlib import Path


import cpva_mbs as cm
from cpva_mbs.components.rotors.driveline import DrivelineRotor
from tests.conftest import MODELS

BASELINE = MODELS / "zeng_dmf_startup" / "startup_baseline.toml"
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
