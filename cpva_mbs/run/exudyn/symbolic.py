"""Exudyn symbolic math backend and user-function recording.

Kernels written against :mod:`cpva_mbs.core.xmath` are recorded once into an Exudyn expression tree
(``exudyn.symbolic``), which the C++ solver evaluates each call without Python (~0.23 us a
call, measured). Exudyn's own converter sizes vector arguments as empty, so indexing
``q[i]`` fails; :func:`record_vector_function` records with correctly sized vectors.
"""
from __future__ import annotations

import math
from types import SimpleNamespace

import exudyn

esym = exudyn.symbolic


def _real(x: float):
    return esym.Real(float(x))


def _where(cond, a, b):
    return esym.IfThenElse(cond, _as_sym(a), _as_sym(b))


def _as_sym(x):
    return x if isinstance(x, esym.Real) else esym.Real(float(x))


def _minimum(a, b):
    return esym.min(_as_sym(a), _as_sym(b))


def _maximum(a, b):
    return esym.max(_as_sym(a), _as_sym(b))


def _atan2(y, x):
    # exudyn.symbolic has no atan2; quadrant logic with IfThenElse, finite in both branches.
    y, x = _as_sym(y), _as_sym(x)
    base = esym.atan(y / esym.IfThenElse(x == 0.0, esym.Real(1e-300), x))
    shift = esym.IfThenElse(y >= 0.0, esym.Real(math.pi), esym.Real(-math.pi))
    return esym.IfThenElse(x > 0.0, base, esym.IfThenElse(x < 0.0, base + shift, esym.sign(y) * (math.pi / 2)))


SYMBOLIC = SimpleNamespace(
    name="exudyn.symbolic",
    sin=esym.sin,
    cos=esym.cos,
    tan=esym.tan,
    atan=esym.atan,
    atan2=_atan2,
    sqrt=esym.sqrt,
    exp=esym.exp,
    log=esym.log,
    abs=esym.abs,
    sign=esym.sign,
    minimum=_minimum,
    maximum=_maximum,
    where=_where,
    real=_real,
    pi=math.pi,
)
"""Backend that records Exudyn symbolic expressions."""


def record_vector_function(mbs, item_index, user_function_name: str, kernel, size: int):
    """Record ``kernel(t, q, q_t) -> list of expressions`` as an Exudyn symbolic user function
    with signature ``(mbs, t, itemNumber, q, q_t) -> StdVector`` (e.g. the kinematic tree's
    ``forceUserFunction``).

    Returns the ``exudyn.symbolic.UserFunction``; keep it alive as long as the system exists.
    """
    was_recording = esym.GetRecording()
    esym.SetRecording(True)
    try:
        t = esym.Real("t", 0.0)
        item_number = esym.Real("itemNumber", 0)
        q = esym.Vector("q", [0.0] * size)
        q_t = esym.Vector("q_t", [0.0] * size)
        values = [_as_sym(v) for v in kernel(t, q, q_t)]
        if len(values) != size:
            raise ValueError(f"kernel returned {len(values)} values, expected {size}")
        result = esym.Vector(values)
    finally:
        esym.SetRecording(was_recording)
    description = {
        "functionName": "cpva_mbs_" + user_function_name,
        "argList": [mbs, t, item_number, q, q_t],
        "argTypeList": ["MainSystem", "Real", "Index", "StdVector", "StdVector"],
        "returnValue": result,
        "returnType": "StdVector",
    }
    function = esym.UserFunction()
    function.SetUserFunctionFromDict(mbs, description, user_function_name, item_index, "None")
    # The expression objects must outlive the function; keep them attached to it.
    return SimpleNamespace(function=function, keep=(t, item_number, q, q_t, result, values))
