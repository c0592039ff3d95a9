"""``python -m haic.bench [--task T] [--envs N] [--steps S] [--threads K]``: the binding's overhead.

Steps one :class:`haic.VecEnv` with zero actions through ``step()`` (numpy in, numpy out, the
info dict) and then the same envs from Rust alone (``_rust_only_seconds``), and prints env
steps/s of each and their ratio (the issue's goal: ≤ 1.1) as JSON.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from . import VecEnv


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--task", default="default")
    ap.add_argument("--envs", type=int, default=64)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args()
    env = VecEnv(a.task, a.envs, seed=0, threads=a.threads)
    act = np.zeros((a.envs, env.num_actions), np.float32)
    for _ in range(10):
        env.step(act)
    t0 = time.perf_counter()
    for _ in range(a.steps):
        env.step(act)
    py_s = time.perf_counter() - t0
    rust_s = env._rust_only_seconds(a.steps)
    n = a.envs * a.steps
    print(json.dumps({
        "task": a.task, "envs": a.envs, "steps": a.steps, "threads": a.threads,
        "python_env_steps_per_s": n / py_s, "rust_env_steps_per_s": n / rust_s, "ratio": py_s / rust_s,
    }))


if __name__ == "__main__":
    main()
