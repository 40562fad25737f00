#!/bin/bash
# The LAMMPS side of the cross-check: for each scene file given, our filling settled by lscd
# (`lscd run --settled-state`, the same bed as the recorded run of that scene: same step, same
# kinetic energy), exported with our contact law (`lscd export --lammps --start-from`), sheared
# by LAMMPS to the scene's end, and its dumps coarse-grained by our analysis into
# OUT/NAME/lammps.fields.json. Two runs at a time; a run with its fields file is skipped.
#
#   recordings/crosscheck/run_lammps.sh OUT recordings/floor/fields/study-ar1-*.toml
#
# Needs lscd (target/release/lscd, or LSCD=...) and lmp (Debian package lammps) on PATH.
# Averages as the reduced study: from t = 2.5 s in 0.5 s batches (AVERAGE_FROM, BATCH).
set -u
out=$1; shift
lscd=${LSCD:-target/release/lscd}
average_from=${AVERAGE_FROM:-2.5}
batch=${BATCH:-0.5}
export OMP_NUM_THREADS=1
one() {
  scene=$1
  name=$(basename "$scene" .toml)
  dir=$out/$name
  [ -f "$dir/lammps.fields.json" ] && return 0
  mkdir -p "$dir"
  # Settling ends well before 1 s for the study's spheres; the run stops at 1 s at the latest.
  if [ ! -f "$dir/settled.json" ]; then
    "$lscd" run --headless --scene "$scene" --until 1.0 --threads 1 --name "settle-$name-$$" \
      --settled-state "$dir/settled.json" > "$dir/settle.log" 2>&1 || { echo "$name: settling failed"; return 1; }
  fi
  "$lscd" export --lammps "$scene" "$dir/lammps" --start-from "$dir/settled.json" > "$dir/export.log" 2>&1 \
    || { echo "$name: export failed (see $dir/export.log)"; return 1; }
  start=$(date +%s)
  (cd "$dir/lammps" && lmp -in in.scene -log lammps.log > lmp.out 2>&1) || { echo "$name: lmp failed"; return 1; }
  echo "$name: LAMMPS wall $(( $(date +%s) - start )) s" | tee "$dir/lammps.wall"
  "$lscd" coarse-grain --lammps "$dir/lammps" --fields-out "$dir/lammps.fields.json" \
    --average-from "$average_from" --batch-duration "$batch" >> "$dir/export.log" 2>&1 \
    || { echo "$name: coarse-graining failed (see $dir/export.log)"; return 1; }
}
for scene in "$@"; do
  one "$scene" &
  while [ "$(jobs -rp | wc -l)" -ge 2 ]; do sleep 5; done
done
wait
