"""Gymnasium's Pendulum-v1 dynamics in numpy, for the bridge's tests.

The step follows gymnasium/envs/classic_control/pendulum.py's formulas and numpy types (a
float32 action array clipped to the torque bounds, a float64 state, a float32 observation);
the start is drawn with common/seeding.h's generator, as the native Pendulum::Reset draws
it, so that the native environment can be compared with this one step by step. Gymnasium
itself is not needed.
"""

import numpy as np

from toy_double_integrator import Rng


class Box:
    def __init__(self, low, high, dtype):
        self.low = np.asarray(low, dtype=dtype)
        self.high = np.asarray(high, dtype=dtype)
        self.shape = self.low.shape
        self.dtype = np.dtype(dtype)


def angle_normalize(x):
    return ((x + np.pi) % (2 * np.pi)) - np.pi


class Pendulum:
    max_episode_steps = 200

    def __init__(self, g=10.0):
        self.max_speed, self.max_torque, self.dt = 8, 2.0, 0.05
        self.g, self.m, self.l = g, 1.0, 1.0
        high = np.array([1.0, 1.0, self.max_speed], dtype=np.float32)
        self.observation_space = Box(-high, high, np.float32)
        self.action_space = Box([-self.max_torque], [self.max_torque], np.float32)
        self.state = np.zeros(2)

    def _observation(self):
        th, thdot = self.state
        return np.array([np.cos(th), np.sin(th), thdot], dtype=np.float32)

    def reset(self, seed=None, options=None):
        rng = Rng(seed or 0)
        th = rng.uniform(-np.pi, np.pi)
        thdot = rng.uniform(-1.0, 1.0)
        self.state = np.array([th, thdot])
        return self._observation(), {}

    def step(self, action):
        assert isinstance(action, np.ndarray) and action.dtype == np.float32, type(action)
        th, thdot = self.state
        u = np.clip(action, -self.max_torque, self.max_torque)[0]
        costs = angle_normalize(th) ** 2 + 0.1 * thdot**2 + 0.001 * (u**2)
        gravity = 3 * self.g / (2 * self.l) * np.sin(th)
        new_thdot = np.clip(thdot + (gravity + 3.0 / (self.m * self.l**2) * u) * self.dt,
                            -self.max_speed, self.max_speed)
        self.state = np.array([th + new_thdot * self.dt, new_thdot])
        return self._observation(), -costs, False, False, {}
