"""``cpva-mbs animate`` (:mod:`cpva_mbs.cli.animate`) without rendering or Exudyn: the
renderer (:func:`cpva_mbs.plots.animation.animate`) and, for a model, the run are replaced by
stubs, so what the command passes on, where it writes by default, the result cache and each
documented bad option (exit 2, one line naming the flag, nothing simulated) are checked."""
from __future__ import annotations

import numpy as np
import pytest

import cpva_mbs as cm
import cpva_mbs.plots.animation as animation
from cpva_mbs.cli.animate import FLAGS
from cpva_mbs.cli.app import _parser
from cpva_mbs.cli.exit_codes import ExitCode
from cpva_mbs.plots.animation import MAX_FRAMES
from cpva_mbs.run.cache import cache_key
from cpva_mbs.run.simulate import history_key

from .conftest import PM1, one_error_line, synthetic_result


@pytest.fixture
def stubs(monkeypatch):
    """``cm.simulate`` and the renderer replaced; ``stubs.runs`` and ``stubs.renders`` list their calls."""

    class Stubs:
        runs: list = []
        renders: list = []
        results: list = []

    stub = Stubs()
    stub.runs, stub.renders, stub.results = [], [], []

    def simulate(model, **kwargs):
        stub.runs.append((model, kwargs))
        stub.results.append(synthetic_result(model, acceleration=1.0, swing=0.01, samples_per_period=8))
        return stub.results[-1]

    def render(result, model, path, **kwargs):
        stub.renders.append((result, model, path, kwargs))
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(b"GIF89a")
        return path

    monkeypatch.setattr(cm, "simulate", simulate)
    monkeypatch.setattr(animation, "animate", render)
    return stub


@pytest.fixture
def stored(tmp_path):
    """A stored result (0 to 2 s) of the paper's order-1 point masses."""
    model = cm.load_model(PM1).with_end_time(2.0)
    return synthetic_result(model, acceleration=1.0, swing=0.01).save(tmp_path / "run.npz")


def test_parser_defaults(tmp_path):
    args = _parser().parse_args(["animate", "r.npz"])
    assert args.source == "r.npz"
    assert (args.start, args.end, args.speed, args.fps, args.frame, args.dpi) == (None, None, 1.0, 25.0, "rotor", 80.0)
    assert (args.out, args.end_time, args.cache, args.no_cache, args.quiet, args.no_limits) == (
        None, None, None, False, False, False)
    args = _parser().parse_args(["animate", "m.toml", "--start", "1", "--end", "2", "--speed", "0.1", "--fps", "10",
                                 "--frame", "ground", "--dpi", "40", "--out", str(tmp_path / "a.gif"), "--end-time",
                                 "3", "--cache", str(tmp_path), "--no-cache", "--quiet", "--no-limits"])
    assert (args.start, args.end, args.speed, args.fps, args.frame, args.dpi, args.out, args.end_time, args.cache) == (
        1.0, 2.0, 0.1, 10.0, "ground", 40.0, tmp_path / "a.gif", 3.0, tmp_path)
    assert args.no_cache and args.quiet and args.no_limits


def test_a_stored_result_is_animated_beside_it_with_the_options(stubs, stored, run_cli):
    code, stdout, stderr = run_cli("animate", stored, "--start", "0.5", "--end", "1.5", "--speed", "0.5", "--fps",
                                   "10", "--frame", "ground", "--dpi", "40", "--no-limits")
    assert code == ExitCode.OK, stderr
    expected = stored.with_name("run_animation.gif")
    assert stdout == f"written {expected}\n" and stderr == ""
    ((result, model, path, kwargs),) = stubs.renders
    assert path == expected and model is None and stubs.runs == []
    np.testing.assert_array_equal(result.time, cm.load_result(stored).time)  # the stored run itself
    assert kwargs == {"start": 0.5, "end": 1.5, "speed": 0.5, "fps": 10.0, "frame": "ground", "dpi": 40.0,
                      "limits": False, "flags": FLAGS}


def test_a_model_is_simulated_compact_once_then_read_from_the_cache(stubs, run_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cache = tmp_path / "cache"
    code, stdout, stderr = run_cli("animate", PM1, "--end-time", "2", "--cache", cache, "--quiet")
    assert code == ExitCode.OK, stderr
    expected = tmp_path / "results" / "pm_order1" / "pm_order1_animation.gif"
    assert stdout == f"written {expected.relative_to(tmp_path)}\n" and expected.is_file()
    ((model, kwargs),) = stubs.runs
    assert model.simulation.end_time == 2.0
    assert kwargs == {"progress": False, "limits": True, "full_history": False}
    key = cache_key(model, history=history_key(model, False))  # the key a study's case has
    assert (cache / f"{key}.npz").is_file()
    assert stubs.renders[0][1].simulation.end_time == 2.0  # the model goes to the renderer with its result

    code, stdout, stderr = run_cli("animate", PM1, "--end-time", "2", "--cache", cache, "--quiet")
    assert code == ExitCode.OK and len(stubs.runs) == 1  # not simulated again
    assert one_error_line(stderr) == f"cpva-mbs: note: result from the cache {cache / f'{key}.npz'}"
    np.testing.assert_array_equal(stubs.renders[1][0].time, stubs.results[0].time)  # the cached run

    code, _, stderr = run_cli("animate", PM1, "--end-time", "2", "--cache", cache, "--no-cache", "--quiet")
    assert code == ExitCode.OK and len(stubs.runs) == 2 and stderr == ""


@pytest.mark.parametrize("extra, flag, words", [
    (["--frame", "sideways"], "--frame", "expected one of rotor, ground, got 'sideways'"),
    (["--dpi", "5"], "--dpi", "expected a number from 10 to 600, got 5.0"),
    (["--start", "50"], "--start", "50.0 s is outside the run (0 to 40 s)"),
    (["--end", "-1"], "--end", "-1.0 s is outside the run (0 to 40 s)"),
    (["--start", "2", "--end", "1"], "--end", "the window 2 to 1 s is empty: expected end > start"),
    (["--speed", "0"], "--speed", "expected a number > 0, got 0.0"),
    (["--fps", "-5"], "--fps", "expected a number > 0, got -5.0"),
    (["--fps", "nan"], "--fps", "expected a number > 0, got nan"),
    (["--end-time", "0"], "--end-time", "expected a positive number of seconds, got 0.0"),
    (["--out", "x.avi"], "--out", "x.avi: expected a file name ending in .gif or .mp4, got '.avi'"),
])
def test_bad_options_for_a_model_exit_2_before_it_is_simulated(stubs, run_cli, tmp_path, monkeypatch, extra, flag,
                                                                words):
    monkeypatch.chdir(tmp_path)
    code, stdout, stderr = run_cli("animate", PM1, "--no-cache", *extra)
    assert code == ExitCode.BAD_INPUT and stdout == ""
    assert one_error_line(stderr) == f"cpva-mbs: error: {flag}: {words}"
    assert stubs.runs == [] and stubs.renders == []


def test_too_many_frames_exit_2_naming_no_limits(stubs, run_cli, tmp_path):
    frames = round(25.0 * 40.0 / 0.05)  # the whole 40 s run at --speed 0.05 and 25 frames/s
    assert frames > MAX_FRAMES
    code, _, stderr = run_cli("animate", PM1, "--no-cache", "--speed", "0.05", "--out", tmp_path / "a.gif")
    assert code == ExitCode.BAD_INPUT
    line = one_error_line(stderr)
    assert line.startswith(f"cpva-mbs: error: --start: {frames:,} frames (40 s at speed 0.05 and 25 frames/s) exceed "
                           f"the limit of {MAX_FRAMES:,}") and "--no-limits" in line
    assert stubs.runs == []


def test_a_dpi_outside_10_to_600_exits_2_naming_it(stored, run_cli):
    """The real renderer refuses it before drawing a frame."""
    code, _, stderr = run_cli("animate", stored, "--dpi", "5", "--out", stored.with_name("a.gif"))
    assert code == ExitCode.BAD_INPUT
    assert one_error_line(stderr) == "cpva-mbs: error: --dpi: expected a number from 10 to 600, got 5.0"
    assert not stored.with_name("a.gif").exists()


@pytest.mark.parametrize("name, content, words", [
    ("none.npz", None, "no such file (expected a result .npz or a model .toml)"),
    ("notes.txt", b"text", "expected a result file (.npz) or a model file (.toml)"),
])
def test_a_source_that_is_neither_result_nor_model_exits_2(stubs, run_cli, tmp_path, name, content, words):
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    code, _, stderr = run_cli("animate", path)
    assert code == ExitCode.BAD_INPUT
    assert one_error_line(stderr) == f"cpva-mbs: error: RESULT_OR_MODEL: {path}: {words}"
    assert stubs.renders == []


def test_a_damaged_result_file_exits_2_naming_it(stubs, stored, run_cli):
    stored.write_bytes(stored.read_bytes()[:200])  # cut short, as by a killed writer
    code, _, stderr = run_cli("animate", stored)
    assert code == ExitCode.BAD_INPUT
    line = one_error_line(stderr)
    assert line.startswith(f"cpva-mbs: error: {stored}: not a readable result file (")
    assert stubs.renders == []


def test_an_output_folder_that_cannot_be_made_exits_2_naming_out(stubs, stored, run_cli, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("a file, not a folder")
    code, _, stderr = run_cli("animate", stored, "--out", blocker / "a.gif")
    assert code == ExitCode.BAD_INPUT
    line = one_error_line(stderr)
    assert line.startswith("cpva-mbs: error: --out: ") and str(blocker) in line
    assert stubs.renders == []
