#!/usr/bin/env python3
"""Means of two teachers' training logs per equal env-step window (the dynamics-to-critic A/B).

usage: summarize.py ARM_A/log.csv ARM_B/log.csv [WINDOW_ENV_STEPS] > summary.csv

Arm A: dynamics parameters in `privileged` (the actor's and the critic's); arm B: the same flags
with `[observation] dynamics_to_actor = false` (critic only). Rows of both logs are compared up to
the shorter log's env steps, windowed by env steps (default 250 000).
"""
import csv
import sys

KEYS = [
    ("success_rate", "train_success"),
    ("mean_episode_length", "train_episode_length"),
    ("eval_episode_length", "eval_frame0_length"),
    ("eval_success", "eval_success"),
    ("term/contact_lost", "share_contact_lost"),
    ("term/torso_pos", "share_torso_pos"),
]


def load(path):
    return [r for r in csv.DictReader(open(path))]


def mean(rows, key):
    v = [float(r[key]) for r in rows if r.get(key) not in (None, "", "nan")]
    return sum(v) / len(v) if v else float("nan")


def main():
    a, b = load(sys.argv[1]), load(sys.argv[2])
    window = int(sys.argv[3]) if len(sys.argv) > 3 else 250_000
    start = int(a[0]["env_steps"]) - 2048 if a else 0
    end = min(int(a[-1]["env_steps"]), int(b[-1]["env_steps"]))
    out = csv.writer(sys.stdout)
    out.writerow(["env_steps_from", "env_steps_to"] + [f"{n}_{arm}" for _, n in KEYS for arm in "AB"])
    lo = start
    while lo < end:
        hi = min(lo + window, end)
        sel = lambda rows: [r for r in rows if lo < int(r["env_steps"]) <= hi]
        ra, rb = sel(a), sel(b)
        cells = []
        for k, _ in KEYS:
            cells += [f"{mean(ra, k):.4f}", f"{mean(rb, k):.4f}"]
        out.writerow([lo, hi] + cells)
        lo = hi


if __name__ == "__main__":
    main()
