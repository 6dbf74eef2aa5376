"""The Exudyn adapter loads Exudyn's module without range checks (exudynCPPfast) when it can (the CPU
and OS support AVX2; otherwise the regular exudynCPP), silently (stdout belongs to the caller),
and it computes what the regular module computes: a roller-slot run (Newton tolerance 1e-10,
so that only round-off is left) agrees to round-off. Each module choice needs its own
interpreter."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.exudyn  # child processes simulate with Exudyn

ROOT = Path(__file__).resolve().parents[2]

RUN = """
import json, sys
from dataclasses import replace
import cpva_mbs as cm
from cpva_mbs.run.assembly import build_tree
from cpva_mbs.run.exudyn import solve
model = cm.load_model(sys.argv[1])
(group,) = model.absorbers
model = replace(model, absorbers=(replace(group, initial_swing=0.05),))
raw = solve(build_tree(model), end_time=0.05, step=2.5e-4, solver="generalized_alpha", newton_tolerance=1e-10)
print(json.dumps({"module": raw.info["exudyn_module"], "q": raw.q.tolist(), "q_tt": raw.q_tt[:, 0].tolist()}))
"""


def _python(code: str, *args: str, **env: str) -> subprocess.CompletedProcess:
    environment = {k: v for k, v in os.environ.items() if k not in ("EXUDYN_MODULE", "CPVA_MBS_EXUDYN")}
    environment.update(env)
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, cwd=ROOT,
                          env=environment, timeout=300, check=True)


def _avx2() -> bool:
    """Whether this CPU and OS run AVX2, asked of NumPy's runtime dispatch (its own CPUID and
    XGETBV check, not Exudyn's), else of /proc/cpuinfo."""
    try:
        from numpy._core._multiarray_umath import __cpu_features__  # NumPy >= 2
    except ImportError:
        try:
            from numpy.core._multiarray_umath import __cpu_features__  # NumPy 1.x
        except ImportError:
            __cpu_features__ = {}
    if "AVX2" in __cpu_features__:
        return bool(__cpu_features__["AVX2"])
    try:
        return "avx2" in Path("/proc/cpuinfo").read_text().split()
    except OSError:
        return False


FAST = "exudynCPPfast" if _avx2() else "exudynCPP"  # what "when it can" means on this machine


def test_engine_loads_the_fast_module_when_it_can_silently():
    code = "import cpva_mbs.run.exudyn, exudyn; print(exudyn._compiledModuleName)"
    assert _python(code).stdout == f"{FAST}\n"  # nothing else on stdout
    assert _python(code, CPVA_MBS_EXUDYN="regular").stdout == "exudynCPP\n"


def test_fast_and_regular_modules_compute_the_same_motion(models_dir):
    path = str(models_dir / "cirelli_morphologies" / "cs_conv_order1.toml")
    runs = {m: json.loads(_python(RUN, path, CPVA_MBS_EXUDYN=m).stdout) for m in ("fast", "regular")}
    assert runs["fast"]["module"] == FAST and runs["regular"]["module"] == "exudynCPP"
    q = {m: np.array(r["q"]) for m, r in runs.items()}
    acc = {m: np.array(r["q_tt"]) for m, r in runs.items()}
    assert np.ptp(q["regular"][:, 1]) > 0.01  # the pendulum swings
    np.testing.assert_allclose(q["fast"], q["regular"], rtol=0, atol=1e-11)
    # accelerations carry the stiff contact (k ~ 4e8 N/m): round-off shows at 1e-7 of them,
    # Newton's tolerance (1e-6, the default) at 1e-5 and more
    assert np.abs(acc["fast"] - acc["regular"]).max() < 1e-6 * np.abs(acc["regular"]).max()
