"""The Exudyn adapter: the only package that imports Exudyn.

Exudyn 1.13.6 ships two compiled modules: ``exudynCPP`` (range checks) and ``exudynCPPfast``
(no range checks, AVX2). The adapter loads the fast one when it is the first to import Exudyn
in the process, the CPU has AVX2 and nothing else was asked for (``sys.exudynFast`` or
``EXUDYN_MODULE`` set; ``CPVA_MBS_EXUDYN=regular`` keeps the regular module). Measured on the
roller-slot model: a Newton residual costs 12.5 instead of 17.1 us, and the results equal the
regular module's to round-off (1e-9 over 4 s of the CS cases; tests/integration/
test_split_trees.py). Which module ran is recorded in every result (``exudyn_module``).
"""
import contextlib
import io
import os
import sys


def _import_exudyn() -> None:
    if "exudyn" in sys.modules:  # already chosen by whoever imported it first
        return
    wanted = os.environ.get("CPVA_MBS_EXUDYN", "fast").strip().lower() != "regular"
    ask = wanted and not hasattr(sys, "exudynFast") and not os.environ.get("EXUDYN_MODULE")
    if ask:
        sys.exudynFast = True
    try:
        # Exudyn announces the fast module on stdout, which belongs to the caller
        # (``cpva-mbs simulate --json`` prints exactly one JSON object there).
        with contextlib.redirect_stdout(io.StringIO()):
            import exudyn  # noqa: F401
    finally:
        if ask:
            del sys.exudynFast


_import_exudyn()

# One question per module: assembly (TreeSystem -> Exudyn items), solvers (solver types and
# settings), pre_step (the start of every step), events_stepper (the contact-event pendula),
# solution (the stored samples), diagnostics (signals and checks on them), run (solve),
# accuracy (period_error), plus partition, reduced, symbolic and linearize.
from cpva_mbs.run.exudyn.accuracy import period_error  # noqa: E402
from cpva_mbs.run.exudyn.assembly import SYMBOLIC_MAX_SIZE, build_system  # noqa: E402
from cpva_mbs.run.exudyn.diagnostics import evaluate_diagnostics  # noqa: E402
from cpva_mbs.run.exudyn.run import solve  # noqa: E402
from cpva_mbs.run.exudyn.solution import RawSolution  # noqa: E402
from cpva_mbs.run.exudyn.solvers import EXPLICIT  # noqa: E402

__all__ = ["EXPLICIT", "SYMBOLIC_MAX_SIZE", "RawSolution", "build_system", "evaluate_diagnostics", "period_error",
           "solve"]
