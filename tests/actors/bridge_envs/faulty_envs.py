"""Environments that break the bridge's interface in one way each, for its error tests.

Each has three observations (the step count, the episode's seed modulo 1000 and a zero),
one action in [-1, 1] and a step limit of 20, and misbehaves only where its name says.
Standard library only.
"""

import os
import sys
import time


class Box:
    def __init__(self, low, high):
        self.low = list(low)
        self.high = list(high)
        self.shape = (len(self.low),)


class Counter:
    """Well behaved: the observation counts steps."""

    max_episode_steps = 20

    def __init__(self):
        self.observation_space = Box([0.0] * 3, [100.0] * 3)
        self.action_space = Box([-1.0], [1.0])
        self.steps = 0

    def reset(self, seed=None, options=None):
        self.steps = 0
        self.seed = (seed or 0) % 1000
        return [0.0, float(self.seed), 0.0], {}

    def step(self, action):
        self.steps += 1
        return [float(self.steps), float(self.seed), 0.0], -1.0, False, False, {}


class RaisesOnStep(Counter):
    """Raises on its `at_step`-th step, counted over all episodes."""

    def __init__(self, at_step=3):
        super().__init__()
        self.at_step = at_step
        self.total_steps = 0

    def step(self, action):
        self.total_steps += 1
        if self.total_steps >= self.at_step:
            raise RuntimeError(f"boom at step {self.total_steps}")
        return super().step(action)


class WrongObservationSize(Counter):
    def step(self, action):
        super().step(action)
        return [1.0, 2.0, 3.0, 4.0, 5.0], -1.0, False, False, {}


class NonFiniteObservation(Counter):
    def step(self, action):
        super().step(action)
        return [float("nan"), 0.0, 0.0], -1.0, False, False, {}


class OldGymStep(Counter):
    """gym < 0.26: step returns (obs, reward, done, info)."""

    def step(self, action):
        obs, reward, terminated, truncated, info = super().step(action)
        return obs, reward, terminated, info


class ExitsOnStep(Counter):
    def step(self, action):
        print("ExitsOnStep: leaving now", file=sys.stderr, flush=True)
        os._exit(7)


class HangsOnStep(Counter):
    def step(self, action):
        time.sleep(60)
        return super().step(action)


class NoStepLimit(Counter):
    max_episode_steps = None


class Noisy(Counter):
    """Prints on stdout and stderr on every call, which must not disturb the protocol."""

    def reset(self, seed=None, options=None):
        print("Noisy: reset to stdout")
        return super().reset(seed=seed)

    def step(self, action):
        print(f"Noisy: step {self.steps + 1} to stdout", flush=True)
        print(f"Noisy: step {self.steps + 1} to stderr", file=sys.stderr)
        return super().step(action)


class EchoAction:
    """Observes the action it was given; a 2-dimensional box of other bounds than [-1, 1]."""

    max_episode_steps = 5

    def __init__(self):
        self.observation_space = Box([-100.0] * 2, [100.0] * 2)
        self.action_space = Box([-2.0, 0.0], [2.0, 10.0])

    def reset(self, seed=None, options=None):
        return [0.0, 0.0], {}

    def step(self, action):
        return [float(action[0]), float(action[1])], 0.0, False, False, {}


class FailsAtTheEnd(Counter):
    """Terminates at step 3 with MetaDrive-style failure flags from its keyword arguments."""

    def __init__(self, **flags):
        super().__init__()
        self.flags = flags

    def step(self, action):
        obs, reward, _, _, _ = super().step(action)
        if self.steps < 3:
            return obs, reward, False, False, {"crash_vehicle": False, "out_of_road": False}
        return obs, reward, True, False, dict(self.flags)
