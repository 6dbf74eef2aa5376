"""Pausing Python's cyclic garbage collector over a long loop.

A contact-event run's solver loop and the join of its segments allocate many short-lived
small objects (one step hook call per step, ~10 us) while the process holds many long-lived
ones (the modes' history, the run's arrays and their views); the collector's passes over the
latter cost about 5 % of such a run. Nothing in these loops makes reference cycles that must
be freed before it ends, and the collector is re-enabled (when it was on) on the way out.
"""
from __future__ import annotations

import contextlib
import gc


@contextlib.contextmanager
def paused_collection():
    """Run the ``with`` block with the cyclic garbage collector disabled (reference counting
    still frees everything that is not in a cycle); restore its state afterwards."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()
