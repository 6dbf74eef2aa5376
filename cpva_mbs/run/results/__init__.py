"""Simulation results: arrays plus metadata, saved atomically to ``.npz`` and reloaded.

A result is *full* (every solver output step of every coordinate, as :func:`cpva_mbs.run.simulate`
returns it) or *compact* (:meth:`Result.compact`: what the attenuation analysis and the
figures need, a few percent of the size). What the command line, the studies and the
baseline cache store is compact unless a full history is asked for (``--full-history``).

- :mod:`~cpva_mbs.run.results.result`: the :class:`Result` data class, its channel accessors and
  :meth:`Result.to_pandas`;
- :mod:`~cpva_mbs.run.results.result_io`: its ``.npz`` file (:meth:`Result.save`,
  :func:`load_result`);
- :mod:`~cpva_mbs.run.results.compaction`: its compact form (what a compact result holds and how
  exact it is).
"""
from cpva_mbs.run.results.compaction import (EXTRA_BLOCKS_PER_PERIOD, SAMPLES_PER_TOP_ORDER, SPECTRUM_TOLERANCE,
                                         STATE_CHANGES_MIN_BUDGET, TRACK_SAMPLES_PER_BASE_PERIOD,
                                         TRANSIENT_DECIMATION, compact_result)
from cpva_mbs.run.results.result import Result, load_result
from cpva_mbs.run.results.result_io import FORMAT_VERSION, READABLE_VERSIONS, read_result, write_result

__all__ = [
    "EXTRA_BLOCKS_PER_PERIOD", "FORMAT_VERSION", "READABLE_VERSIONS", "Result", "SAMPLES_PER_TOP_ORDER",
    "SPECTRUM_TOLERANCE", "STATE_CHANGES_MIN_BUDGET", "TRACK_SAMPLES_PER_BASE_PERIOD", "TRANSIENT_DECIMATION",
    "compact_result", "load_result", "read_result", "write_result",
]
