"""MetaDrive's MetaDriveEnv for the bridge (README.md beside this file, "MetaDrive").

One MetaDriveEnv per process (MetaDrive allows only one engine per process, and the bridge
gives every environment a process of its own), configured so that one environment serves
both seed ranges of MetaDrive's generalisation protocol:

- training episodes (reset(seed=s), s any 64-bit number from the actor) run on scenario
  train_start_seed + s % train_scenarios;
- evaluation episode i (reset_evaluation(i)) runs on held-out scenario test_start_seed + i,
  the same scenario for every arm and seed, so evaluations are paired.

The info dict is passed on as MetaDrive fills it (crash_vehicle, crash_object, out_of_road,
arrive_dest, ...); the run config names which keys are failures (env.python.crash_info_keys,
env.python.out_of_road_info_keys). Imported by bridge_server.py from this folder, so
env.python.path is not needed for it; MetaDrive itself must be importable by
env.python.executable.
"""

from metadrive.envs.metadrive_env import MetaDriveEnv


class MetaDriveAdapter:
    def __init__(self, config=None, train_start_seed=1000, train_scenarios=1000,
                 test_start_seed=0, evaluation_episodes=10):
        if train_scenarios < 1 or evaluation_episodes < 1:
            raise ValueError("train_scenarios and evaluation_episodes must be positive")
        train = range(train_start_seed, train_start_seed + train_scenarios)
        test = range(test_start_seed, test_start_seed + evaluation_episodes)
        if set(train) & set(test):
            raise ValueError(f"training scenarios {train} overlap the evaluation scenarios {test}")
        self.train_start_seed = train_start_seed
        self.train_scenarios = train_scenarios
        self.test_start_seed = test_start_seed
        self.evaluation_episodes = evaluation_episodes
        first = min(train.start, test.start)
        last = max(train.stop, test.stop)
        # MetaDrive accepts reset(seed) only within [start_seed, start_seed + num_scenarios).
        self.env = MetaDriveEnv(dict(config or {}, start_seed=first, num_scenarios=last - first))
        self.observation_space = self.env.observation_space
        self.action_space = self.env.action_space
        self.max_episode_steps = int(self.env.config["horizon"] or 0)

    def reset(self, seed=None, options=None):
        scenario = self.train_start_seed + (seed or 0) % self.train_scenarios
        return self.env.reset(seed=scenario)

    def reset_evaluation(self, index):
        return self.env.reset(seed=self.test_start_seed + index)

    def step(self, action):
        return self.env.step(action)

    def close(self):
        self.env.close()
