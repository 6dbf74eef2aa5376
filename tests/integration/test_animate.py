"""Animations of a stored result (``cpva-mbs animate``, ``study --animate``): frame count and
size read back from the written GIF, roller colours against the stored contact states of the
full result, impact flashes, one-line errors with exit code 2."""
from __future__ import annotations

import importlib.util
import math
import textwrap
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from matplotlib.colors import to_rgba
from PIL import Image

import cpva_mbs as cm
from cpva_mbs.cli import main
from cpva_mbs.contact.states import IMPACT, LIFTED, ROLLING
from cpva_mbs.plots.animation import animate, animation_frame, contact_states_at, frame_times

pytestmark = pytest.mark.exudyn  # simulates with Exudyn

ROOT = Path(__file__).resolve().parents[2]
LIFT_OFF = ROOT / "models" / "contact_events" / "lift_off.toml"


@pytest.fixture(scope="module")
def lift_off():
    """The shipped lift-off scenario (0.3 s, rollers thrown off their edges from 0.05 s on):
    the model, its full result and the compact result the command line stores."""
    model = cm.load_model(LIFT_OFF)
    full = cm.simulate(model, progress=False)
    return model, full, full.compact()


def _held(times: np.ndarray, codes: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Zero-order hold of the stored samples ``(times, codes)`` at ``at``."""
    return codes[np.clip(np.searchsorted(times, at, side="right") - 1, 0, len(times) - 1)].astype(int)


def test_gif_of_a_short_run_has_the_expected_frames_and_size(lift_off, tmp_path):
    model, _, compact = lift_off
    start, end, speed, fps, dpi = 0.05, 0.058, 0.02, 20.0, 40
    path = animate(compact, model, tmp_path / "lift.gif", start=start, end=end, speed=speed, fps=fps, dpi=dpi)
    with Image.open(path) as im:
        assert im.format == "GIF"
        assert im.n_frames == round(fps * (end - start) / speed) == 8
        assert im.size == (256, 320)  # the 6.4 x 8 in frame at 40 dpi
        assert im.info["duration"] == pytest.approx(1000.0 / fps)
    assert not list(tmp_path.glob(".*.tmp"))  # written through a temporary file, renamed


def test_compact_result_keeps_every_contact_state_change(lift_off):
    _, full, compact = lift_off
    changes = compact.history["contact_state_changes"]
    rng = np.random.default_rng(3)
    at = np.sort(rng.uniform(full.time[0], full.time[-1], 4000))
    for tag in ("roller_slot[0].0.A", "roller_slot[0].0.B"):
        expected = _held(full.time, full.extra[f"{tag}.contact_state"], at)
        assert len(set(expected)) >= 2  # rolling and lifted both occur: the comparison can fail
        times, codes = (np.asarray(v, float) for v in changes[tag])
        assert np.array_equal(_held(times, codes, at), expected)
    # and within the compact result's budget: fewer entries than its samples
    assert sum(len(v[0]) for v in changes.values()) <= len(compact.time)


@pytest.mark.parametrize("which", ["full", "compact"])
def test_roller_colours_follow_the_stored_states(lift_off, which):
    from cpva_mbs.plots.mechanism import STATE_COLOURS

    model, full, compact = lift_off
    result = full if which == "full" else compact
    kw = dict(start=0.04, end=0.3, speed=0.26, fps=10.0, dpi=30)  # 10 frames, 0.026 s apart
    times = frame_times(result, start=kw["start"], end=kw["end"], speed=kw["speed"], fps=kw["fps"])
    seen = set()
    for index in (0, 2, 5, 8):
        fig, rollers, t = animation_frame(result, model, index, **kw)
        assert t == pytest.approx(times[index])
        for tag in ("roller_slot[0].0.A", "roller_slot[0].0.B"):
            state = int(_held(full.time, full.extra[f"{tag}.contact_state"], np.array([t]))[0])
            seen.add(state)
            assert tag in rollers, sorted(rollers)
            assert to_rgba(rollers[tag].get_facecolor()) == pytest.approx(to_rgba(STATE_COLOURS[state]))
        # the group is one representative: every pendulum's rollers show its state
        other = rollers.get("roller_slot[0].3.A")
        if other is not None:
            assert to_rgba(other.get_facecolor()) == pytest.approx(to_rgba(rollers["roller_slot[0].0.A"].get_facecolor()))
    assert {ROLLING, LIFTED} <= seen  # before the reversal rolling, after it lifted


def test_an_impact_flashes_in_the_frame_after_it(lift_off):
    _, full, _ = lift_off
    extra = dict(full.extra)
    cap = np.zeros_like(full.time)
    i = int(np.searchsorted(full.time, 0.1234))
    cap[i] = 5.0  # one sample of end-cap force, shorter than a frame
    extra["roller_slot[0].0.A.cap_force"] = cap
    states = extra["roller_slot[0].0.B.contact_state"].copy()
    j = int(np.searchsorted(full.time, 0.2001))
    states[j] = IMPACT
    extra["roller_slot[0].0.B.contact_state"] = states
    result = replace(full, extra=extra)
    times = frame_times(result, start=0.1, end=0.3, speed=1.0, fps=100.0)  # frames 0.01 s apart
    _, impacts = contact_states_at(result, times)
    a = np.flatnonzero(impacts["roller_slot[0].0.A"])
    b = np.flatnonzero(impacts["roller_slot[0].0.B"])
    assert list(a) == [int(math.ceil((full.time[i] - 0.1) / 0.01 - 1e-9))]  # the first frame at or after it
    assert list(b) == [int(math.ceil((full.time[j] - 0.1) / 0.01 - 1e-9))]


def _error(capsys, argv) -> tuple[int, str]:
    code = main(argv)
    err = capsys.readouterr().err.strip()
    return code, err


def test_cli_animates_a_stored_result_and_refuses_bad_options(lift_off, tmp_path, capsys):
    _, _, compact = lift_off
    stored = compact.save(tmp_path / "lift.npz")
    out = tmp_path / "anim" / "lift.gif"
    code = main(["animate", str(stored), "--start", "0.05", "--end", "0.06", "--speed", "0.05", "--fps", "10",
                 "--dpi", "30", "--frame", "ground", "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    with Image.open(out) as im:
        assert im.n_frames == 2
    cases = {
        "--start": ["--start", "0.5"],  # the run ends at 0.3 s
        "--end": ["--start", "0.1", "--end", "0.05"],
        "--frame": ["--frame", "sideways"],
        "--no-limits": ["--speed", "1e-5"],  # 750,000 frames
        "--out": ["--out", str(tmp_path / "lift.avi")],
    }
    for flag, extra in cases.items():
        argv = ["animate", str(stored), *extra]
        if "--out" not in extra:
            argv += ["--out", str(tmp_path / "x.gif")]
        code, err = _error(capsys, argv)
        assert code == 2, (flag, err)
        assert len(err.splitlines()) == 1 and err.startswith("cpva-mbs: error: ") and flag in err, (flag, err)
    assert not (tmp_path / "x.gif").exists()


def test_mp4_needs_imageio_ffmpeg(lift_off, tmp_path, capsys):
    """With imageio-ffmpeg an MP4 is written; without it a .mp4 is refused naming the package."""
    present = importlib.util.find_spec("imageio_ffmpeg") is not None
    stored = lift_off[2].save(tmp_path / "lift.npz")
    out = tmp_path / "lift.mp4"
    code, err = _error(capsys, ["animate", str(stored), "--start", "0.05", "--end", "0.06", "--speed", "0.05",
                                "--fps", "10", "--dpi", "30", "--out", str(out)])
    if present:
        assert code == 0 and out.stat().st_size > 0, err
    else:
        assert code == 2 and len(err.splitlines()) == 1 and "imageio-ffmpeg" in err and "--out" in err, err
        assert not out.exists()


def test_study_animate_renders_a_case_from_its_cache(tmp_path, capsys):
    study = tmp_path / "tiny.toml"
    study.write_text(textwrap.dedent(f"""
        [study]
        name = "tiny"
        overrides = {{ "simulation.end_time" = 1.0, "analysis.steady_from" = 0.5, "excitation.ramp_time" = 0.25 }}
        [[cases]]
        model = "{ROOT / 'models' / 'cirelli_morphologies' / 'pm_order1.toml'}"
        label = "PM"
    """))
    out = tmp_path / "out"
    gif = tmp_path / "pm.gif"
    anim = ["study", str(study), "--out", str(out), "--animate", "pm_order1", "--start", "0.5", "--end", "0.6",
            "--speed", "0.1", "--fps", "5", "--dpi", "30", "--animation-out", str(gif)]
    code, err = _error(capsys, anim)  # nothing cached yet: refused, nothing simulated
    assert code == 2 and len(err.splitlines()) == 1 and "not in the cache" in err and "--animate" in err, err
    assert main(["study", str(study), "--out", str(out), "--workers", "1", "--no-plots", "--quiet"]) == 0
    capsys.readouterr()
    assert main(anim) == 0, capsys.readouterr().err
    with Image.open(gif) as im:
        assert im.n_frames == 5 and im.size == (192, 240)
    code, err = _error(capsys, [*anim[:4], "--animate", "nope"])
    assert code == 2 and len(err.splitlines()) == 1 and "'nope'" in err and "pm_order1" in err, err
    code, err = _error(capsys, [*anim[:4], "--end", "0.6"])  # an animation option without --animate
    assert code == 2 and len(err.splitlines()) == 1 and "--end is an animation option" in err, err


def test_api_doc_animation_block_runs(tmp_path, monkeypatch):
    """The docs/api.md "Animation" block, as written (the shipped model's path made absolute)."""
    monkeypatch.chdir(tmp_path)
    text = (ROOT / "docs" / "api.md").read_text()
    block = text.split("## Animation\n", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    namespace: dict = {}
    exec(compile(block.replace('"models/', f'"{ROOT}/models/'), "api.md", "exec"), namespace)
    assert len(namespace["times"]) == 25
    for name in ("lift_off.gif", "lift_off_ground.gif"):
        with Image.open(tmp_path / name) as im:
            assert im.n_frames == 25
    assert namespace["t"] == pytest.approx(namespace["times"][10])


def test_compact_track_gives_the_pose_before_the_window(tmp_path):
    """Before its steady window a compact result's samples are coarse; its track of every
    channel (16 per base period) gives the swing and the rotor's angle the full result has
    there, also after a save and load."""
    from cpva_mbs.plots.animation import rotor_angle_at, swings_at

    model = cm.load_model(ROOT / "models" / "cirelli_morphologies" / "cs_conv_order1.toml").with_end_time(3.0)
    model = cm.replace_path(model, "analysis.steady_from", 1.5)
    full = cm.simulate(model, progress=False)
    compact = cm.load_result(full.compact().save(tmp_path / "c.npz"))
    track = compact.history["track"]
    period = 2 * math.pi / model.speed
    assert track["step"] == pytest.approx(period / 16)
    at = np.linspace(0.0, 1.4, 2000)
    ref = np.column_stack([np.interp(at, full.time, full.swing[:, j]) for j in range(full.swing.shape[1])])
    amplitude = np.abs(ref).max()
    # linear interpolation of a sine sampled 16 times per period is off by at most
    # 1 - cos(pi / 16) = 1.9 % of its amplitude: the track's and the raw samples' together 3.8 %
    assert np.abs(swings_at(compact, at) - ref).max() < 0.038 * amplitude
    coarse = np.interp(at, compact.time, compact.swing[:, 0])  # the compact samples alone
    assert np.abs(coarse - ref[:, 0]).max() > 0.1 * amplitude  # ... would not
    assert rotor_angle_at(compact, at) == pytest.approx(np.interp(at, full.time, full.rotor_angle), abs=1e-3)
