#!/bin/bash
# Side-by-side throughput of lscd and the LIGGGHTS / LAMMPS anchors (../shared/anchors), in one
# sitting, alternating runs. Needs the Debian packages liggghts, lammps and openmpi-bin and a
# release build (cargo build --release). Usage: daemon/benches/anchors_side_by_side.sh [ANCHORS_DIR]
set -e
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
SRC=${1:-$ROOT/../shared/anchors}
LSCD=$ROOT/target/release/lscd
L=$(mktemp -d /tmp/lsc-anchors.XXXX)
cp -r "$SRC"/* "$L"/
MPI="mpirun --allow-run-as-root -np 2"
rate() { grep 'Loop time' $1 | tail -1 | awk '{printf "%.3f", $12*$9/$4/1e6}'; }
load() { cut -d" " -f1 /proc/loadavg; }
ours() { python3 -c "import json,sys;d=json.load(open(sys.argv[1]));b=d.get('body_steps_per_second');print(round(d['particle_steps_per_second']/1e6,3),'M sphere-steps/s', '' if b is None else f'{b/1e6:.3f} M body-steps/s', 'contacts/sphere', round(d['contacts_per_particle'],3))" $1; }
# Preparation (not timed): the settled sphere beds and the rod bed of the anchors.
cd $L/liggghts
$MPI liggghts -in in.settle -log log.settle > /dev/null
liggghts -in in.todump -log log.todump > /dev/null
python3 make_data.py settled_4318.dump 1 1 settled_4318.data > /dev/null
python3 make_data.py settled_4318.dump 2 4 settled_34544.data > /dev/null
cd $L/lammps
python3 make_rods.py > /dev/null
$MPI lmp -in in.rods -var mode settle -var relax 10000 -log log.rods_settle > /dev/null
# Measured runs.
cd $L/liggghts
for np in 1 2; do
  cmd="liggghts"; [ $np = 2 ] && cmd="$MPI liggghts"
  $cmd -in in.bench -var data settled_4318.data -var N 20000 -log log.s4318_np$np > /dev/null
  echo "LIGGGHTS 4318 np$np: $(rate log.s4318_np$np) M particle-steps/s (load $(load))"
  $LSCD bench --threads $np --json > $L/lscd_4318_t$np.json 2>/dev/null
  echo "lscd     4318 t$np:  $(ours $L/lscd_4318_t$np.json) (load $(load))"
done
for np in 1 2; do
  cmd="liggghts"; [ $np = 2 ] && cmd="$MPI liggghts"
  $cmd -in in.bench -var data settled_34544.data -var N 5000 -log log.s34544_np$np > /dev/null
  echo "LIGGGHTS 34544 np$np: $(rate log.s34544_np$np) M particle-steps/s (load $(load))"
  $LSCD bench --threads $np --particles 34544 --steps 5000 --json > $L/lscd_34544_t$np.json 2>/dev/null
  echo "lscd     34544 t$np:  $(ours $L/lscd_34544_t$np.json) (load $(load))"
done
cd $L/lammps
for np in 1 2; do
  cmd="lmp"; [ $np = 2 ] && cmd="$MPI lmp"
  $cmd -in in.rods -var N 5000 -var data rods_settled.data -var relax 1000 -log log.rods_np$np > /dev/null
  echo "LAMMPS rods np$np: $(rate log.rods_np$np) M sphere-steps/s (load $(load))"
  $LSCD bench --rods --threads $np --steps 5000 --settle 0.2 --json > $L/lscd_rods_t$np.json 2>/dev/null
  echo "lscd   rods t$np:  $(ours $L/lscd_rods_t$np.json) (load $(load))"
done
echo "logs and JSON in $L"
