"""Model files: valid ones load with the right SI values; bad ones give errors that name the
file, the field and what was expected."""
from __future__ import annotations

import math
import textwrap

import pytest

import cpva_mbs as cm
from cpva_mbs.core.errors import ModelError

GOOD = """
[meta]
title = "t"
[rotor]
type = "rigid"
inertia = 0.06
speed_rpm = 875.0
[excitation]
ramp_time = 5.0
orders = [1.0]
amplitudes = [5.698]
[[absorbers]]
morphology = "point_mass"
count = 2
mass = 1.435
pivot_radius = 0.03621
length = 0.03621
[simulation]
end_time = 40.0
[analysis]
steady_from = 20.0
"""


def write(tmp_path, text, name="m.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_good_file_loads_in_si(tmp_path):
    model = cm.load_model(write(tmp_path, GOOD))
    assert model.rotor.speed == pytest.approx(875.0 * 2 * math.pi / 60)
    (group,) = model.absorbers
    assert group.morphology == "point_mass" and group.count == 2 and group.mass == 1.435
    assert model.excitation.phases == (0.0,)
    assert model.steady_from() == 20.0


def test_tuning_order_sets_length(tmp_path):
    text = GOOD.replace("length = 0.03621", "tuning_order = 2.0")
    (group,) = cm.load_model(write(tmp_path, text)).absorbers
    assert group.length == pytest.approx(0.03621 / 4)
    assert group.design().linear_order == pytest.approx(2.0)


def test_shipped_models_load(models_dir):
    files = sorted(models_dir.rglob("*.toml"))
    assert files
    for path in files:
        if path.name.startswith("study"):
            continue
        model = cm.load_model(path)
        assert model.meta.source, f"{path} has no source citation"


BAD = [
    # (replace this, with that, field named in the message, words expected in the message)
    ("mass = 1.435", "mass = -1.0", "absorbers[0]", "> 0"),
    ("mass = 1.435", "mass = 0.0", "absorbers[0].mass", "> 0"),
    ("mass = 1.435", 'mass = "heavy"', "absorbers[0].mass", "number"),
    ("mass = 1.435", "mass = nan", "absorbers[0].mass", "finite"),
    ("inertia = 0.06", "inertia = inf", "rotor.inertia", "finite"),
    ("count = 2", "count = 0", "absorbers[0].count", ">= 1"),
    ("count = 2", "count = 2.0", "absorbers[0].count", "integer"),
    ("length = 0.03621", "length = 0.0", "absorbers[0].length", "> 0"),
    ("length = 0.03621", "lenght = 0.03621", "absorbers[0].length", "length"),
    ("length = 0.03621", "length = 0.03621\ntuning_order = 1.0", "absorbers[0].length", "exactly one"),
    ("amplitudes = [5.698]", "amplitudes = [5.698, 1.0]", "excitation.amplitudes", "2"),
    ('morphology = "point_mass"', 'morphology = "point_mas"', "absorbers[0].morphology", "point_mass"),
    ('type = "rigid"', 'type = "rigit"', "rotor.type", "rigid"),
    ("speed_rpm = 875.0", "speed_rmp = 875.0", "rotor.speed_rpm", "speed_rmp"),
    ("speed_rpm = 875.0", "", "rotor.speed_rpm", "missing"),
    ("steady_from = 20.0", "steady_from = 50.0", "analysis.steady_from", "before"),
    ("end_time = 40.0", "end_time = -1.0", "simulation.end_time", "> 0"),
    ("orders = [1.0]", "orders = []", "excitation.orders", "non-empty"),
    ("orders = [1.0]", "orders = [0.0]", "excitation.orders", "> 0"),
    ("[analysis]", "[analysis]\nbins = \"some\"", "analysis.bins", "harmonics"),
    ("[meta]", "[metta]", "metta", "unknown"),
]


@pytest.mark.parametrize("old, new, field, words", BAD)
def test_bad_field_is_named(tmp_path, old, new, field, words):
    assert old in GOOD
    path = write(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(ModelError) as info:
        cm.load_model(path)
    message = str(info.value)
    assert str(path) in message
    assert field in message
    assert words in message


def test_toml_syntax_error_gives_line(tmp_path):
    text = textwrap.dedent(GOOD).replace("count = 2", "count = = 2")
    line = text.splitlines().index("count = = 2") + 1
    path = write(tmp_path, text)
    with pytest.raises(ModelError, match=rf"TOML syntax error.*line {line}\b"):
        cm.load_model(path)


def test_missing_file(tmp_path):
    with pytest.raises(ModelError, match="file not found"):
        cm.load_model(tmp_path / "nope.toml")


def test_rotor_section_required(tmp_path):
    path = write(tmp_path, "[meta]\ntitle = 'x'\n")
    with pytest.raises(ModelError, match=r"rotor: missing required field"):
        cm.load_model(path)


T_GOOD = """
[rotor]
inertia = 0.06
speed_rpm = 875.0
[excitation]
orders = [1.0]
amplitudes = [5.698]
[[absorbers]]
morphology = "trapezoidal"
count = 2
chord_angle_deg = 40.0
link_angle_deg = 10.0
mass_offset = 0.02503
link_length = 0.02541
chord_distance = 0.07243
mass = 1.435
inertia = 8.7215e-05
[[absorbers]]
morphology = "point_mass"
count = 2
mass = 0.2085
pivot_radius = 0.06557
tuning_order = 2.0
"""


@pytest.mark.exudyn  # simulates with Exudyn
def test_trapezoidal_and_point_mass_groups_mix(tmp_path):
    model = cm.load_model(write(tmp_path, T_GOOD))
    t, pm = model.absorbers
    assert t.morphology == "trapezoidal" and pm.morphology == "point_mass"
    assert t.design().linear_order == pytest.approx(0.9987, abs=1e-4)  # Table 2 row
    run = cm.simulate(model.with_end_time(0.2), progress=False)
    # the two synchronous T pendula run as one representative (simulate_each = false), the
    # two point-mass pendula each
    assert run.swing.shape == (len(run.time), 3)


@pytest.mark.parametrize(
    "old, new, field, words",
    [
        ("link_angle_deg = 10.0", "link_angle_deg = 95.0", "absorbers[0].link_angle_deg", "<= 80"),
        ("link_length = 0.02541", "link_length = -0.02541", "absorbers[0].link_length", "> 0"),
        ("link_length = 0.02541", "link_length = 0.02541\ntuning_order = 1.0", "absorbers[0].link_length", "exactly one"),
        ("chord_angle_deg = 40.0", "chord_angle_deg = 0.0", "absorbers[0].chord_angle_deg", "> 0"),
        ("inertia = 8.7215e-05", "inertia = -1.0", "absorbers[0].inertia", ">= 0"),
        # l' sin(alpha) > r tan(Psi/2): the convergent links cross, no coupler is left
        ("link_angle_deg = 10.0\nmass_offset = 0.02503\nlink_length = 0.02541",
         "link_angle_deg = 80.0\nmass_offset = 0.02503\nlink_length = 0.03", "absorbers[0]", "coupler"),
    ],
)
def test_bad_trapezoid_is_named(tmp_path, old, new, field, words):
    path = write(tmp_path, T_GOOD.replace(old, new, 1))
    with pytest.raises(ModelError) as info:
        cm.load_model(path)
    assert str(path) in str(info.value) and field in str(info.value) and words in str(info.value), str(info.value)


def test_trapezoid_tuning_order_designs_the_links(tmp_path):
    text = T_GOOD.replace("link_length = 0.02541", "tuning_order = 1.0").replace("mass_offset = 0.02503\n", "")
    (t, _) = cm.load_model(write(tmp_path, text)).absorbers
    assert t.design().linear_order == pytest.approx(1.0, rel=1e-9)


CS_GOOD = T_GOOD.replace('morphology = "trapezoidal"', 'morphology = "roller_slot"').replace(
    "inertia = 8.7215e-05", "inertia = 8.7215e-05\nroller_radius = 0.005\nroller_mass = 0.005"
)


@pytest.mark.parametrize(
    "old, new, field, words",
    [
        ("roller_radius = 0.005", "roller_radius = 0.03", "absorbers[0]", "roller_radius"),
        ("roller_mass = 0.005", "", "absorbers[0].roller_mass", "missing"),
        ("roller_mass = 0.005", "roller_mass = 0.005\n[absorbers.contact]\nstiffnes = 1e8", "absorbers[0].contact.stiffnes", "unknown"),
        ("roller_mass = 0.005", "roller_mass = 0.005\n[absorbers.friction]\nstatic = -0.3", "absorbers[0].friction.static", ">= 0"),
        ("roller_mass = 0.005", "roller_mass = 0.005\nslot_clearance = -1e-5", "absorbers[0].slot_clearance", ">= 0"),
    ],
)
def test_bad_roller_slot_fields(tmp_path, old, new, field, words):
    path = write(tmp_path, CS_GOOD.replace(old, new, 1))
    with pytest.raises(ModelError) as info:
        cm.load_model(path)
    assert str(path) in str(info.value) and field in str(info.value) and words in str(info.value), str(info.value)


def test_roller_slot_defaults_are_the_papers_si_values(tmp_path):
    (cs, _) = cm.load_model(write(tmp_path, CS_GOOD)).absorbers
    assert cs.contact.stiffness == pytest.approx(2.4e5 * 1000**1.08)  # 240,000 N/mm^1.08 in SI
    assert cs.friction.static == 0.3 and cs.friction.dynamic == 0.2
    assert cs.friction.transition_velocity == pytest.approx(0.01) and cs.friction.max_stiction_deformation == pytest.approx(1e-4)
    assert cs.roller_inertia == pytest.approx(0.5 * 0.005 * 0.005**2)  # solid disc
