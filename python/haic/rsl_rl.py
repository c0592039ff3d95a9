"""rsl_rl's ``VecEnv`` over :class:`haic.VecEnv` (rsl_rl ≥ 5: TensorDict observations).

    import haic, haic.rsl_rl
    from rsl_rl.runners import OnPolicyRunner
    env = haic.rsl_rl.RslRlVecEnv(haic.VecEnv("default", 64, seed=1, threads=2))
    runner = OnPolicyRunner(env, haic.rsl_rl.default_train_cfg(), log_dir="runs/rsl", device="cpu")
    runner.learn(100)

Observations are the TensorDict ``{policy, privileged, world_model}`` (float32 ``[num_envs, dim]``);
:func:`default_train_cfg` maps the actor to ``policy`` + ``privileged`` (the privileged teacher)
and the critic to the same, as the paper's teacher. ``extras["time_outs"]`` carries the clip-end
time-outs (rsl_rl bootstraps them); ``extras["log"]`` the mean weighted reward terms
(``/reward/<term>``) and the terminations of the episodes that ended in the step
(``/termination/<rule>``, counts).

Each step's observation tensors are new (the binding returns fresh numpy arrays), so the
TensorDict rsl_rl keeps from the previous step is never written over.
"""

from __future__ import annotations

import numpy as np
import torch
from rsl_rl.env import VecEnv as _RslVecEnv
from tensordict import TensorDict

from . import VecEnv


class RslRlVecEnv(_RslVecEnv):
    """rsl_rl's environment interface over a :class:`haic.VecEnv` (CPU tensors)."""

    def __init__(self, env: VecEnv, device: str = "cpu"):
        self.env = env
        self.num_envs = env.num_envs
        self.num_actions = env.num_actions
        self.max_episode_length = env.max_episode_length
        self.device = device
        self.cfg = {"task": env.task, "layout": env.layout, "dt": env.dt}
        self.episode_length_buf = torch.from_numpy(env.episode_steps.astype(np.int64))
        self._obs = self._tensordict(env.observations())
        self._terms = env.reward_terms

    def _tensordict(self, obs: dict) -> TensorDict:
        return TensorDict({k: torch.from_numpy(v) for k, v in obs.items()}, batch_size=[self.num_envs], device=self.device)

    def get_observations(self) -> TensorDict:
        return self._obs

    def step(self, actions: torch.Tensor):
        a = actions.detach().to("cpu", torch.float32).contiguous().numpy()
        obs, rewards, terminated, time_outs, info = self.env.step(a)
        # rsl_rl reads the episode lengths the runner may have randomized; ours are the env's.
        self.episode_length_buf = torch.from_numpy(self.env.episode_steps.astype(np.int64))
        self._obs = self._tensordict(obs)
        log = {f"/reward/{t}": float(v) for t, v in zip(self._terms, info["reward_terms"].mean(axis=0))}
        for e in info["episodes"]:
            key = f"/termination/{e['termination'] or 'time_out'}"
            log[key] = log.get(key, 0.0) + 1.0
        extras = {"time_outs": torch.from_numpy(time_outs), "log": log}
        dones = torch.from_numpy(terminated | time_outs)
        return self._obs, torch.from_numpy(rewards).to(self.device), dones.to(self.device), extras


def default_train_cfg(num_steps_per_env: int = 32, mini_batches: int = 2, save_interval: int = 50) -> dict:
    """rsl_rl ≥ 5 `OnPolicyRunner` settings with the paper's PPO table (ELU MLPs [512, 256, 256]
    actor / [512, 256, 128] critic, clip 0.2, entropy 0.001, lr 3e-4 adaptive at KL 0.01, 3 epochs,
    γ 0.99, λ 0.95, grad norm 1.0, σ₀ 1.0, normalized observations); `mini_batches` 2 suits 64
    CPU envs (the paper's 8 are for 4096)."""
    gaussian = {"class_name": "rsl_rl.modules.GaussianDistribution", "init_std": 1.0}
    return {
        "num_steps_per_env": num_steps_per_env,
        "save_interval": save_interval,
        "obs_groups": {"actor": ["policy", "privileged"], "critic": ["policy", "privileged"]},
        "actor": {
            "class_name": "rsl_rl.models.MLPModel",
            "hidden_dims": [512, 256, 256],
            "activation": "elu",
            "obs_normalization": True,
            "distribution_cfg": gaussian,
        },
        "critic": {
            "class_name": "rsl_rl.models.MLPModel",
            "hidden_dims": [512, 256, 128],
            "activation": "elu",
            "obs_normalization": True,
        },
        "algorithm": {
            "class_name": "rsl_rl.algorithms.PPO",
            "num_learning_epochs": 3,
            "num_mini_batches": mini_batches,
            "clip_param": 0.2,
            "gamma": 0.99,
            "lam": 0.95,
            "value_loss_coef": 1.0,
            "entropy_coef": 0.001,
            "learning_rate": 3e-4,
            "max_grad_norm": 1.0,
            "use_clipped_value_loss": True,
            "schedule": "adaptive",
            "desired_kl": 0.01,
        },
    }
