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


def with_contact_model(model, contact_model: str):
    """``model`` with every roller-slot group switched to ``contact_model``."""
    from dataclasses import replace

    return replace(model, absorbers=tuple(
        g.with_contact_model(contact_model) if g.morphology == "roller_slot" else g for g in model.absorbers))
