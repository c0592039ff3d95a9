"""A Gymnasium vector environment over :class:`haic.VecEnv`.

``HaicVectorEnv("default", num_envs=8)`` follows Gymnasium's ``VectorEnv`` API (≥ 1.0):
``reset(seed=None)`` → ``(obs, info)``, ``step(actions)`` → ``(obs, rewards, terminations,
truncations, info)``, with the ``policy`` group as the observation (``obs_group`` picks another;
``"policy+privileged"`` concatenates the teacher's input) and a ``Box(-inf, inf)`` observation
space, a ``Box(-inf, inf, (23,))`` action space (action units: rad / action scale, see the README).
Finished envs reset inside the step (Gymnasium's "next-step" autoreset is not used: the observation
after a done is already the new episode's, ``info["episodes"]`` describes the finished ones).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from . import VecEnv


class HaicVectorEnv(gym.vector.VectorEnv):
    metadata = {"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP}

    def __init__(self, task: str, num_envs: int, seed: int = 0, threads: int = 1, physics: str = "randomized", obs_group: str = "policy"):
        self.env = VecEnv(task, num_envs, seed=seed, threads=threads, physics=physics)
        self.num_envs = num_envs
        self._groups = obs_group.split("+")
        layout = self.env.layout
        for g in self._groups:
            if g not in layout:
                raise ValueError(f"obs_group: expected groups among {sorted(layout)} joined by '+', found {obs_group!r}")
        dim = sum(sum(size for _, _, size in layout[g]) for g in self._groups)
        self.single_observation_space = gym.spaces.Box(-np.inf, np.inf, (dim,), np.float32)
        self.single_action_space = gym.spaces.Box(-np.inf, np.inf, (self.env.num_actions,), np.float32)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, num_envs)
        self._seed = seed

    def _obs(self, obs: dict) -> np.ndarray:
        if len(self._groups) == 1:
            return obs[self._groups[0]]
        return np.concatenate([obs[g] for g in self._groups], axis=1)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None and seed != self._seed:
            # A new seed is a new batch (the Rust envs are seeded at construction).
            self.env = VecEnv(self.env.task, self.num_envs, seed=seed, threads=1)
            self._seed = seed
        start = (options or {}).get("start")
        return self._obs(self.env.reset(start)), {}

    def step(self, actions):
        obs, rewards, terminated, time_outs, info = self.env.step(np.ascontiguousarray(actions, dtype=np.float32))
        return self._obs(obs), rewards, terminated, time_outs, info
