"""Order tracking of a run-up (:func:`cpva_mbs.analysis.run_up_orders`) on a synthetic chirp
with known order content: the exact answer is the amplitude law put into the signal."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cpva_mbs.analysis import RunUpOrders, run_up_orders
from cpva_mbs.core.units import RAD_S_TO_RPM

from tests.helpers.chirp import Chirp


def _Chirp(w0=60.0, w1=130.0, duration=20.0, dt=2e-4) -> Chirp:
    """A rotor swept linearly from w0 to w1 (rad/s) over ``duration`` s whose acceleration
    holds order 1 with amplitude A1 = 500 / w (rad/s^2, falls with speed), order 2 with
    A2 = 0.001 w^2 and a phase, order 3.5 (not tracked, off the 1/N grid of the windows only
    by a half order: it must not leak), and the constant ramp acceleration; largest swing
    0.1 w0 / w rad."""
    return Chirp(lambda theta, w: (500.0 / w) * np.sin(theta) + 0.001 * w**2 * np.sin(2.0 * theta + 0.7)
                 + 3.0 * np.sin(3.5 * theta) + (w1 - w0) / duration, w0, w1, duration, dt, orders=(1.0, 2.0))


def test_order_amplitudes_of_a_chirp_follow_the_law_put_in():
    """Over 8 revolutions the amplitude laws change by < 8 % and are smooth: the window
    average of A(w) equals A at the window's mean speed to (dA/dw dw)^2 / 24 < 0.1 %; the
    resampling by linear interpolation at 2e-4 s (>= 240 samples per order-2 cycle) loses
    < 0.01 %. The order 3.5 and the constant are orthogonal over 8 whole revolutions. An
    amplitude that changes by dA over a window leaks about dA / (pi N |k - j|) into order k
    (orders.py): here < 0.1 % of the other order; 0.3 % covers it."""
    chirp = _Chirp()
    out = run_up_orders(chirp, revolutions=8.0)
    assert isinstance(out, RunUpOrders) and out.orders == (1.0, 2.0)
    w = out.speed_rpm / RAD_S_TO_RPM
    np.testing.assert_allclose(out.order(1.0), 500.0 / w, rtol=3e-3)
    np.testing.assert_allclose(out.order(2.0), 0.001 * w**2, rtol=3e-3)
    # the window's mean speed is the sweep's speed at the window centre (linear sweep), to the
    # one angle sample (of 8 x 64) by which the speed's span and the centre are taken
    np.testing.assert_allclose(w, chirp.w0 + chirp.a * out.time, rtol=1e-3)
    # largest |swing| in each window: 0.1 w0 / w near the window's start
    assert np.all(out.swing_max <= 0.1 + 1e-12) and np.all(out.swing_max > 0.1 * chirp.w0 / w * 0.9)
    assert out.at_speed(2.0, out.speed_rpm[3]) == pytest.approx(out.order(2.0)[3])


def test_baseline_is_attached_and_plotted():
    chirp = _Chirp(duration=5.0)
    out = run_up_orders(chirp, (1.0,), baseline=_Chirp(duration=5.0))
    assert out.baseline is not None
    np.testing.assert_allclose(out.baseline.order(1.0), out.order(1.0))
    ax = out.plot()
    assert len(ax.lines) == 2 and ax.get_xlabel().startswith("mean speed")


def test_a_compact_result_is_refused():
    chirp = _Chirp(duration=2.0)
    chirp.meta["history"] = {"kind": "compact"}
    with pytest.raises(ValueError, match="full-history"):
        run_up_orders(chirp)


def test_untracked_order_is_a_key_error():
    with pytest.raises(KeyError):
        run_up_orders(_Chirp(duration=2.0), (1.0,)).order(2.0)
    assert math.isfinite(run_up_orders(_Chirp(duration=2.0), (1.0,)).order(1.0)[0])
