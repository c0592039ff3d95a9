"""HAIC task environments for Python.

``haic.VecEnv(task, num_envs, seed=0, threads=1, physics="randomized")`` is the Rust batch of
MuJoCo environments (``crates/env``) behind numpy arrays:

* ``reset(start=None) -> obs`` and ``step(actions) -> (obs, rewards, terminated, time_outs, info)``;
  ``actions`` float32 ``[num_envs, 23]`` in ``ACTION_JOINT_NAMES`` order; ``obs`` a dict of the
  groups ``policy``, ``privileged``, ``world_model``, float32 ``[num_envs, dim]``, and the
  critic-only ``dynamics`` where the task sets ``[observation] dynamics_to_actor = false``;
* ``layout`` (group -> ``[(term, start, size), ...]``), ``reward_terms``, ``max_episode_length``,
  ``episode_steps``, ``dt``.

Adapters: :mod:`haic.rsl_rl` (rsl_rl's ``VecEnv``, TensorDict observations) and :mod:`haic.gym`
(a Gymnasium vector env). Bad input raises ``ValueError`` with the CLI's message.
:mod:`haic.motion` loads GMR's motion pickles (what ``haic motion import --from gmr-pkl`` runs).
"""

from ._native import ACTION_JOINT_NAMES, JOINT_NAMES, NUM_ACTIONS, Fnv1a, VecEnv, check_actions

__all__ = ["ACTION_JOINT_NAMES", "JOINT_NAMES", "NUM_ACTIONS", "Fnv1a", "VecEnv", "check_actions"]
__version__ = "0.1.0"
