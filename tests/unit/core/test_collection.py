"""The garbage collector's pause (:mod:`cpva_mbs.core.collection`): off inside, restored after,
also when the block raises; cycles made inside are still collected once it is on again."""
from __future__ import annotations

import gc
import weakref

import pytest

from cpva_mbs.core.collection import paused_collection


class _Node:
    pass


def test_collection_is_paused_inside_and_restored_after():
    assert gc.isenabled()
    with paused_collection():
        assert not gc.isenabled()
    assert gc.isenabled()
    with pytest.raises(RuntimeError), paused_collection():
        raise RuntimeError("inside")
    assert gc.isenabled()
    gc.disable()
    try:
        with paused_collection():
            pass
        assert not gc.isenabled()  # it was off: it stays off
    finally:
        gc.enable()


def test_a_cycle_made_inside_is_collected_afterwards():
    with paused_collection():
        a, b = _Node(), _Node()
        a.other, b.other = b, a
        alive = weakref.ref(a)
        del a, b
        assert alive() is not None  # only the collector frees a cycle
    gc.collect()
    assert alive() is None
