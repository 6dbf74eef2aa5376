"""Shared test setup: headless plotting, a private result cache, and the skip policy.

Skip policy: a test may be skipped only for a missing optional dependency, named with the
``requires`` marker (``@pytest.mark.requires("distributed")``: skipped unless every named
module imports). With ``CPVA_MBS_FAIL_ON_SKIP=1`` (set by ``.ci/run``, which installs every
optional dependency) a session that skipped any test exits non-zero.
"""
from __future__ import annotations

import importlib
import os
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models"
FAIL_ON_SKIP = "CPVA_MBS_FAIL_ON_SKIP"


def _importable(module: str) -> bool:
    try:
        importlib.import_module(module)
    except ImportError:
        return False
    return True


def pytest_runtest_setup(item):
    # The only allowed skip: an optional dependency that is not installed.
    for marker in item.iter_markers(name="requires"):
        if not marker.args:
            raise pytest.UsageError(f"{item.nodeid}: @pytest.mark.requires needs the module name(s)")
        missing = [m for m in marker.args if not _importable(m)]
        if missing:
            pytest.skip(f"optional dependency not installed: {', '.join(missing)} (pip install -e '.[test]')")


_SKIPPED: list[str] = []  # node ids of the skipped tests and modules of this pytest run


def pytest_runtest_logreport(report):
    if report.skipped and not hasattr(report, "wasxfail"):
        _SKIPPED.append(report.nodeid)


def pytest_collectreport(report):
    if report.skipped:  # a module skipped as a whole
        _SKIPPED.append(report.nodeid)


def _fail_on_skip() -> bool:
    return os.environ.get(FAIL_ON_SKIP, "").strip() not in ("", "0")


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    if _fail_on_skip() and _SKIPPED:
        terminalreporter.write_line(
            f"{FAIL_ON_SKIP} is set and {len(_SKIPPED)} test(s) were skipped: the session fails "
            "(every optional dependency must be installed)", red=True, bold=True)


def pytest_sessionfinish(session, exitstatus):
    # CI installs every optional dependency, so a skip there means a test did not run.
    if _fail_on_skip() and _SKIPPED and exitstatus == pytest.ExitCode.OK:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


@pytest.fixture(autouse=True)
def _close_figures():
    # pyplot keeps every figure it made open until it is closed: a worker that runs many
    # plotting tests would hold them all (and matplotlib warns past 20)
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.fixture(autouse=True, scope="session")
def _private_cache(tmp_path_factory):
    # Never read or write the user's cache from tests.
    os.environ["CPVA_MBS_CACHE"] = str(tmp_path_factory.mktemp("cache"))
    yield


def _plain(value):
    """``value`` with NumPy scalars and arrays as Python numbers and lists (a test report's
    properties must serialise, e.g. to pytest-xdist's controller)."""
    if isinstance(value, (list, tuple)):
        return type(value)(_plain(v) for v in value)
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    tolist = getattr(value, "tolist", None)
    return tolist() if callable(tolist) else value


@pytest.fixture
def record_property(record_property):
    """pytest's ``record_property``, storing plain Python values."""

    def record(name: str, value) -> None:
        record_property(name, _plain(value))

    return record


@pytest.fixture
def models_dir() -> Path:
    return MODELS


def with_contact_model(model, contact_model: str):
    """``model`` with every roller-slot group switched to ``contact_model``."""
    from dataclasses import replace

    return replace(model, absorbers=tuple(
        g.with_contact_model(contact_model) if g.morphology == "roller_slot" else g for g in model.absorbers))
