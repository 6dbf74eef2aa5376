"""Shared check of the model-file error tests: a shipped file with one edit is refused with a
:class:`~cpva_mbs.core.errors.ModelError` naming the field (and the file)."""
from __future__ import annotations

from pathlib import Path

import pytest

import cpva_mbs as cm
from cpva_mbs.core.errors import ModelError


def assert_edit_refused(model_file: Path, tmp_path: Path, old: str, new: str, field: str, words: str) -> ModelError:
    """Write ``model_file`` with its first ``old`` replaced by ``new`` and assert that loading
    it raises a ModelError for ``field`` whose message holds ``words``; returns the error."""
    text = Path(model_file).read_text()
    assert old in text, f"{old!r} is not in {model_file}: the edit would test nothing"
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(ModelError) as info:
        cm.load_model(path)
    assert info.value.field == field, str(info.value)
    assert words in str(info.value), str(info.value)
    return info.value
