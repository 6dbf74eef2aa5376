"""A Result-like synthetic run-up (a chirp) for the run-up analysis tests: the exact answer is
the order content put into the signal."""
from __future__ import annotations

import numpy as np

from tests.helpers.group_models import group_model


class Chirp:
    """Result-like: a rotor swept linearly from w0 to w1 (rad/s) over ``duration`` s, its
    acceleration ``acc(theta, w)``; two roller pendula (group 0) and one point mass (group 1)
    whose swing amplitudes are 0.1 w0/w and 0.05 w0/w rad; optional contact diagnostics. Its
    ``model`` has those two groups (two roller-in-slot pendula, one point mass), the
    excitation ``orders`` and no ramp."""

    def __init__(self, acc=None, w0=60.0, w1=130.0, duration=20.0, dt=2e-4, orders=(1.0,)):
        self.a = (w1 - w0) / duration
        self.time = np.arange(0.0, duration, dt)
        self.w0 = w0
        w = w0 + self.a * self.time
        theta = w0 * self.time + 0.5 * self.a * self.time**2
        self.theta, self.w = theta, w
        self.acc = acc(theta, w) if acc is not None else np.sin(theta) + self.a
        self.model = group_model(("roller_slot", 2), ("point_mass", 1), orders=orders, ramp_time=0.0)
        self.meta = {"history": {"kind": "full"}, "title": "chirp",
                     "swing_limits": {"roller_slot[0]": 0.3, "point_mass[1]": None}}
        self.roles = {"swing": ["roller_slot[0].0", "roller_slot[0].1", "point_mass[1].0"]}
        self.swing = np.sin(theta)[:, None] * (w0 / w)[:, None] * np.array([[0.1, -0.1, 0.05]])
        self.extra = {}
        self.diagnostics_time = self.time

    def channel(self, name: str, derivative: int = 0) -> np.ndarray:
        assert name == "rotor"
        return (self.theta, self.w, self.acc)[derivative]
