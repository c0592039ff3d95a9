#!/usr/bin/env python3
"""Thins a run's log.csv in place to at most 2000 rows, so a committed folder stays small
(board6's full log at 16 k iterations is 14 MB): every k-th iteration, k a multiple of 10 so that
the periodic evaluation's rows (every 10 iterations by default) stay, and the last row (the budget
the README reads). Used by scripts/ship-model.sh and scripts/save-resume.sh; the full log stays in
the run folder. Usage: thin-log.py LOG_CSV"""
import csv
import math
import os
import sys

path = sys.argv[1]
with open(path, newline="") as f:
    rows = list(csv.reader(f))
head, body = rows[0], rows[1:]
if len(body) > 2000:
    k = 10 * math.ceil(len(body) / 20000)
    it = head.index("iteration")
    kept = [r for r in body[:-1] if int(r[it]) % k == 0] + body[-1:]
    with open(path + ".tmp", "w", newline="") as f:
        csv.writer(f, lineterminator="\n").writerows([head] + kept)
    os.replace(path + ".tmp", path)
    print(f"log.csv: {len(body)} rows thinned to {len(kept)} (every {k}th iteration and the last)", file=sys.stderr)
