"""The first stored sample of an explicit run holds the accelerations of the initial state
(Exudyn's explicit solvers store zeros there): what is recovered from the motion at a run's
start (rolling contact forces and the checks on them, e.g. right after a hand-over from the
contact-event model) sees the carrier's true acceleration."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import cpva_mbs as cm
from tests.conftest import MODELS

pytestmark = pytest.mark.exudyn


def _torque_at_start(model):
    """The model's excitation as a cosine (its full amplitude at t = 0), no ramp."""
    exc = dataclasses.replace(model.excitation, phases=tuple(math.pi / 2 for _ in model.excitation.orders),
                              ramp_time=0.0)
    return dataclasses.replace(model, excitation=exc)


def _extrapolated(values: np.ndarray) -> float:
    """Cubic extrapolation of samples 1..4 (uniform step) to sample 0: O(h^4) for smooth motion."""
    return float(4.0 * values[1] - 6.0 * values[2] + 4.0 * values[3] - values[4])


@pytest.mark.parametrize("name", ["cs_conv_order1", "t_conv_order1"])
def test_first_sample_is_the_initial_state_s_acceleration(name):
    """The rolling CS model (compiled right-hand side, 8 pendula) and the trapezoidal one
    (recorded symbolic right-hand side, one representative pendulum)."""
    model = cm.load_model(MODELS / "cirelli_morphologies" / f"{name}.toml")
    group = model.absorbers[0]
    if name.startswith("cs"):
        group = dataclasses.replace(group, contact_model="rolling")
    model = _torque_at_start(dataclasses.replace(model, absorbers=(group,))).with_end_time(0.002)
    result = cm.simulate(model, step=1e-5, progress=False)
    acc = np.asarray(result.rotor_acceleration)
    # the torque is at its peak at t = 0: the rotor accelerates at about T / J from the start
    assert acc[0] > 0.5 * 5.698 / 0.06
    # the smooth motion's extrapolation to t = 0 (step 1e-5 s against the 0.069 s excitation
    # period: the extrapolation's error ~ (h / period)^4, far below 1e-6)
    assert acc[0] == pytest.approx(_extrapolated(acc), rel=1e-6)
