"""Per half-million env steps of each arm's log.csv: training success, episode length, the share
of episodes each termination ended, and the periodic evaluation; writes ab_summary.csv here.
Usage: python3 summarize.py RULE_ON_RUN RULE_OFF_RUN"""
import csv, os, sys

def rows(run):
    with open(os.path.join(run, "log.csv")) as f:
        return list(csv.DictReader(f))

def mean(xs):
    xs = [float(x) for x in xs if x not in ("", None)]
    return sum(xs) / len(xs) if xs else float("nan")

out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "ab_summary.csv")
cols = ["success_rate", "mean_episode_length", "term/fall", "term/contact_lost", "term/torso_pos", "eval_episode_length", "eval_success"]
with open(out, "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["arm", "env_steps_from_M", "iterations"] + cols)
    for arm, run in zip(["contact_lost_on", "contact_lost_off"], sys.argv[1:3]):
        r = rows(run)
        for lo in range(0, 20_000_000, 500_000):
            b = [x for x in r if lo <= int(x["env_steps"]) < lo + 500_000]
            if b:
                w.writerow([arm, lo / 1e6, len(b)] + [f"{mean(x[c] for x in b):.4f}" for c in cols])
print(out)
