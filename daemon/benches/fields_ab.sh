#!/bin/bash
# A/B cost of coarse-graining every field (`lscd bench --rods --fields`) of two lscd binaries
# run at the same moment, 1 thread each on separate cores (swapped every round). The rod bed
# settles the default 0.5 s, so its rods have tumbled (after 0.05 s half of them still lie
# exactly along y, a degenerate case for the caps' closed form). Prints per round the mean ms
# per sample of each (from analysis_fraction and wall_seconds, which every version reports),
# the median of the new one, and the ratio of the means.
# usage: daemon/benches/fields_ab.sh BASE_LSCD NEW_LSCD ROUNDS [STEPS (default 15000)]
set -e
base=$1; new=$2; rounds=$3; steps=${4:-15000}
dir=$(mktemp -d /tmp/lsc-fields-ab.XXXX)
for r in $(seq $rounds); do
  cb=$(( r % 2 )); cn=$(( 1 - cb ))
  taskset -c $cb $base bench --threads 1 --rods --fields --steps $steps --json > $dir/base.json 2>/dev/null &
  taskset -c $cn $new bench --threads 1 --rods --fields --steps $steps --json > $dir/new.json 2>/dev/null &
  wait
  python3 - $r $dir <<'P'
import json, sys
r, d = sys.argv[1], sys.argv[2]
def ms(path):
    j = json.load(open(path))
    f, w = j["analysis_fraction"], j["wall_seconds"]
    median = j.get("analysis_seconds_per_sample")
    return f / (1 + f) * w / (j["steps"] / 200) * 1e3, (median or float("nan")) * 1e3
b, n = ms(d + "/base.json"), ms(d + "/new.json")
print("round %s: base mean %.2f ms | new mean %.2f ms, median %.2f ms | new / base %.2f"
      % (r, b[0], n[0], n[1], n[0] / b[0]))
P
done
