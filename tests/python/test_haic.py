"""The `haic` Python package against the Rust envs: shapes, determinism, errors, adapters."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import haic

ROOT = pathlib.Path(__file__).resolve().parents[2]
HAIC = pathlib.Path(os.environ.get("HAIC_BIN", ROOT / "target" / "release" / "haic"))


def test_shapes_dtypes_and_layout():
    env = haic.VecEnv("default", 3, seed=1)
    obs = env.observations()
    assert set(obs) == {"policy", "privileged", "world_model"}
    layout = env.layout
    for g, arr in obs.items():
        assert arr.dtype == np.float32 and arr.shape[0] == 3
        # The layout tiles the group's columns exactly, in order.
        start = 0
        for _, s, size in layout[g]:
            assert s == start
            start += size
        assert start == arr.shape[1]
    assert env.num_actions == 23 == len(haic.ACTION_JOINT_NAMES)
    assert "wrist" not in " ".join(haic.ACTION_JOINT_NAMES)
    obs, rew, term, tout, info = env.step(np.zeros((3, 23), np.float32))
    assert rew.dtype == np.float32 and rew.shape == (3,)
    assert term.dtype == np.bool_ and tout.dtype == np.bool_ and term.shape == tout.shape == (3,)
    assert info["reward_terms"].shape == (3, len(env.reward_terms))
    # Rewards are the weighted terms' sum.
    np.testing.assert_allclose(info["reward_terms"].sum(axis=1), rew, rtol=1e-5, atol=1e-6)
    assert (info["episode_steps"] >= 1).all()
    assert env.max_episode_length == 300 and abs(env.dt - 0.02) < 1e-12


def test_the_critic_only_dynamics_group_is_listed_and_returned_where_the_task_has_it(tmp_path):
    on = haic.VecEnv("default", 2, seed=4)
    task = tmp_path / "dyn_critic.toml"
    task.write_text('extends = "default"\n[observation]\ndynamics_to_actor = false\n')
    off = haic.VecEnv(str(task), 2, seed=4)
    assert "dynamics" not in on.layout and "dynamics" not in on.observations()
    assert list(off.layout) == ["policy", "privileged", "world_model", "dynamics"]
    (name, start, k), = off.layout["dynamics"]
    assert (name, start) == ("dynamics_params", 0) and k > 0
    a, b = on.observations(), off.observations()
    assert b["dynamics"].shape == (2, k) and b["dynamics"].dtype == np.float32
    # The group is the default layout's `privileged` tail, moved: same seed, same numbers.
    np.testing.assert_array_equal(b["privileged"], a["privileged"][:, :-k])
    np.testing.assert_array_equal(b["dynamics"], a["privileged"][:, -k:])
    obs, *_ = off.step(np.zeros((2, 23), np.float32))
    assert obs["dynamics"].shape == (2, k)


def test_fortran_ordered_actions_are_read_like_c_ordered_ones():
    a = np.random.default_rng(0).uniform(-1, 1, (2, 23)).astype(np.float32)
    e1, e2 = haic.VecEnv("default", 2, seed=5), haic.VecEnv("default", 2, seed=5)
    o1 = e1.step(a)[0]
    o2 = e2.step(np.asfortranarray(a))[0]
    for g in o1:
        assert np.array_equal(o1[g], o2[g])


def _fingerprint(env, steps, seed):
    fp = haic.Fnv1a()
    for s in range(steps):
        obs = env.step(haic.check_actions(env.num_envs, s, seed))[0]
        for g in ("policy", "privileged", "world_model"):
            fp.update(obs[g])
    return fp.hexdigest()


def test_the_same_seed_gives_the_observations_of_haic_task_check_bit_for_bit():
    steps, envs, seed = 30, 3, 7
    py = _fingerprint(haic.VecEnv("default", envs, seed=seed, threads=2), steps, seed)
    again = _fingerprint(haic.VecEnv("default", envs, seed=seed, threads=1), steps, seed)
    other = _fingerprint(haic.VecEnv("default", envs, seed=seed + 1), steps, seed)
    assert py == again and py != other
    if not HAIC.exists():
        pytest.skip(f"{HAIC} not built (cargo build --release -p haic)")
    out = subprocess.run([str(HAIC), "task", "check", "default", "--steps", str(steps), "--envs", str(envs), "--seed", str(seed), "--json"],
                         check=True, capture_output=True, text=True).stdout
    assert json.loads(out)["obs_fnv1a"] == py


@pytest.mark.parametrize(
    "bad, message",
    [
        (np.zeros((2, 23)), "float32"),
        (np.zeros((3, 23), np.float32), "shape [2, 23]"),
        (np.zeros((2, 22), np.float32), "shape [2, 23]"),
        ([[0.0] * 23] * 2, "float32 numpy array"),
        (np.full((2, 23), np.inf, np.float32), "finite"),
    ],
)
def test_bad_actions_raise_value_errors_naming_what_was_expected(bad, message):
    env = haic.VecEnv("default", 2)
    with pytest.raises(ValueError, match=None) as e:
        env.step(bad)
    assert "actions" in str(e.value) and message in str(e.value), str(e.value)
    # The env is still usable afterwards.
    env.step(np.zeros((2, 23), np.float32))


def test_bad_construction_raises_the_clis_messages(tmp_path):
    with pytest.raises(ValueError, match="unknown task `nope`"):
        haic.VecEnv("nope", 2)
    with pytest.raises(ValueError, match="physics"):
        haic.VecEnv("default", 2, physics="wild")
    with pytest.raises(ValueError, match="num_envs"):
        haic.VecEnv("default", 0)
    bad = tmp_path / "bad.toml"
    bad.write_text('extends = "base"\nclip = "embedded:default"\nnot_a_field = 1\n')
    with pytest.raises(ValueError, match="bad.toml"):
        haic.VecEnv(str(bad), 2)
    with pytest.raises(ValueError, match="start"):
        haic.VecEnv("default", 2).reset(start=10_000)


def test_nominal_physics_makes_every_env_the_same_from_one_frame():
    env = haic.VecEnv("default", 3, seed=2, physics="nominal")
    obs = env.reset(start=0)
    obs = env.step(np.zeros((3, 23), np.float32))[0]
    assert np.array_equal(obs["policy"][0], obs["policy"][1]) and np.array_equal(obs["policy"][1], obs["policy"][2])


def test_gymnasium_vector_env():
    gym = pytest.importorskip("gymnasium")
    from haic.gym import HaicVectorEnv

    env = HaicVectorEnv("default", 2, obs_group="policy+privileged")
    obs, _ = env.reset(options={"start": 0})
    assert obs.shape == (2, env.single_observation_space.shape[0]) and env.action_space.shape == (2, 23)
    obs, r, term, trunc, info = env.step(env.action_space.sample() * 0)
    assert obs.shape[0] == 2 and r.shape == (2,) and isinstance(env, gym.vector.VectorEnv)
    with pytest.raises(ValueError, match="obs_group"):
        HaicVectorEnv("default", 2, obs_group="camera")


def test_rsl_rl_trains_default_through_the_adapter_and_writes_its_checkpoint(tmp_path):
    torch = pytest.importorskip("torch")
    pytest.importorskip("rsl_rl")
    from rsl_rl.runners import OnPolicyRunner

    from haic.rsl_rl import RslRlVecEnv, default_train_cfg

    env = RslRlVecEnv(haic.VecEnv("default", 8, seed=3, threads=2))
    cfg = default_train_cfg(num_steps_per_env=16, mini_batches=2, save_interval=1)
    runner = OnPolicyRunner(env, cfg, log_dir=str(tmp_path), device="cpu")
    before = [p.detach().clone() for p in runner.alg.actor.parameters()]
    runner.learn(num_learning_iterations=2)
    after = list(runner.alg.actor.parameters())
    assert any(not torch.equal(a, b) for a, b in zip(after, before)), "PPO moved no actor parameter"
    ckpt = tmp_path / "model_final.pt"
    runner.save(str(ckpt))
    saved = torch.load(ckpt, weights_only=False)
    assert saved["iter"] == runner.current_learning_iteration and any(k.startswith("actor") for k in saved)
    assert list(tmp_path.glob("model_*.pt")), "the runner saved its checkpoints"
