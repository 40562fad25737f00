#!/bin/bash
# A/B throughput of two lscd binaries run at the same moment, 1 thread each on separate cores
# (swapped every round), so both see the same machine noise; prints "round bed base|new rate".
# usage: daemon/benches/ab_simultaneous.sh BASE_LSCD NEW_LSCD ROUNDS   (KINDS="spheres rods")
set -e
base=$1; new=$2; rounds=$3
dir=$(mktemp -d /tmp/lsc-ab.XXXX)
get() { python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["particle_steps_per_second"])' $1; }
for r in $(seq $rounds); do
  for kind in ${KINDS:-spheres rods}; do
    if [ $kind = rods ]; then a="--rods --settle 0.05 --steps 3000"; else a="--settle 0.1 --steps 10000"; fi
    cb=$(( r % 2 )); cn=$(( 1 - cb ))
    taskset -c $cb $base bench --threads 1 $a --json > $dir/base.json 2>/dev/null &
    taskset -c $cn $new bench --threads 1 $a --json > $dir/new.json 2>/dev/null &
    wait
    echo "$r $kind base $(get $dir/base.json)"
    echo "$r $kind new $(get $dir/new.json)"
  done
done
