"""Shared test setup: headless plotting and a private result cache."""
from __future__ import annotations

import os
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models"


@pytest.fixture(autouse=True, scope="session")
def _private_cache(tmp_path_factory):
    # Never read or write the user's cache from tests.
    os.environ["CPVA_MBS_CACHE"] = str(tmp_path_factory.mktemp("cache"))
    yield


@pytest.fixture
def models_dir() -> Path:
    return MODELS
