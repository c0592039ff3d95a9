#!/usr/bin/env python3
"""Per-50-iteration means of two runs' log.csv side by side (the control and the fitted-arms arm
of the push_cart A/B), printed as CSV: python3 summarize.py CONTROL_DIR FIT_DIR > summary.csv.
Only the iterations both runs have are compared (equal env steps: 64 envs x 32 steps each)."""
import csv
import sys

KEYS = ["mean_episode_length", "success_rate", "term/contact_lost", "term/fall", "rew/contact"]


def rows(d):
    with open(f"{d}/log.csv") as f:
        return list(csv.DictReader(f))


def mean(rs, k):
    v = [float(r[k]) for r in rs if r.get(k, "") != ""]
    return sum(v) / len(v) if v else float("nan")


a, b = rows(sys.argv[1]), rows(sys.argv[2])
n = min(len(a), len(b))
w = csv.writer(sys.stdout)
w.writerow(["iterations", "env_steps_end"] + [f"{k}:{arm}" for k in KEYS for arm in ("control", "fit_arms")])
for lo in range(0, n, 50):
    hi = min(n, lo + 50)
    w.writerow([f"{lo + 1}-{hi}", a[hi - 1]["env_steps"]] + [f"{mean(x[lo:hi], k):.4f}" for k in KEYS for x in (a, b)])
