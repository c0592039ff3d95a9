#!/bin/bash
# Interleaved throughput: haic train on default, 64 envs, 2 mini-batches, 30 iterations, seed 3,
# for each binary /tmp/haic_<name> (base = 3e3748a, cur = f7c5e76, split = cc9a6f3, small = this).
cd "$(dirname "$0")/../../.."  # the repository root
out=${OUT:-/tmp/tp3_results.txt}; : > $out
for round in 1 2 3; do
  for b in base cur split small; do
    rm -rf /tmp/tp_run
    extra=""; [ $b != base ] && extra="--eval-every 0"
    /tmp/haic_$b train --task default --envs 64 --mini-batches 2 --iterations 30 --seed 3 $extra --out /tmp/tp_run > /dev/null 2>&1
    python3 - "$b" "$round" >> $out <<'PY'
import csv,sys,statistics
rows=list(csv.DictReader(open('/tmp/tp_run/log.csv')))
r=[row for row in rows if int(row['iteration'])>=3]
sps=[float(x['steps_per_s']) for x in r]
f=lambda k: statistics.mean(float(x[k]) for x in r)
print(sys.argv[1], sys.argv[2], round(statistics.median(sps)), 'sim %.3f infer %.3f learn %.3f'%(f('sim_s'),f('infer_s'),f('learn_s')))
PY
  done
done
for b in split small; do echo "$b bench $(/tmp/haic_$b bench train --task default --envs 64 --iterations 20 --json 2>/dev/null | tail -1)" >> $out; done
echo done >> $out
