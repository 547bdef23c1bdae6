#!/usr/bin/env bash
# Instruction counts (valgrind --tool=callgrind) of the pair loop on the benchmark collision of
# bench_friction.py / bench_pair.py: two 1000-grain BPCA at 1 m/s head-on, dt = fix
# rolling/dt's recommended dt (ndt = 115.0156 normal-period steps), serial. Counts do not depend
# on the machine's load, unlike the timings of the benchmarks (docs/benchmarks/).
#
#   benchmarks/callgrind_collision.sh PLUGIN_DIR OUT_DIR [ours|ours-normal|granular|granular-normal] [STEPS]
#
# PLUGIN_DIR holds a dustaggplugin.so, e.g. a build with line information of the Release flags:
#   cmake -S . -B /tmp/prof -DCMAKE_BUILD_TYPE=RelWithDebInfo \
#         -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O3 -g -DNDEBUG" -DDUSTAGG_BUILD_TESTS=OFF \
#         -DDUSTAGG_BUILD_LIGGGHTS=OFF -DPython_EXECUTABLE=$PWD/.venv/bin/python
#   cmake --build /tmp/prof
# Writes OUT_DIR/cg.out, log.lammps, final.dump (the state after STEPS, default 300) and prints
# the instructions of PairJKRDT::compute (or PairGranular::compute), inclusive.
# NOVG=1: run without valgrind (e.g. to compare final states of two builds). FOPT: extra fix
# rolling/dt keywords (bench_friction.py's variants: FOPT="roll off twist off" is +slide).
# VGOPT: extra valgrind options, e.g. VGOPT=--branch-sim=yes (mispredicted branches, per line
# with callgrind_annotate --show=Ir,Bcm).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
PLUG=$(cd "$1" && pwd); OUT=$2; WHAT=${3:-ours}; STEPS=${4:-300}
V=$ROOT/.venv
LMPDIR=$($V/bin/python -c "import lammps, os; print(os.path.dirname(lammps.__file__))")
MPIDIR=$(dirname "$(find "$V/lib" -name 'libmpi.so*' | head -1)")
export LD_LIBRARY_PATH=$MPIDIR LAMMPS_PLUGIN_PATH=$PLUG
mkdir -p "$OUT"; OUT=$(cd "$OUT" && pwd)
DATA=$OUT/two_bpca.data
[ -f "$DATA" ] || (cd "$ROOT/benchmarks" && $V/bin/python -c \
  "from bench_pair import collision_data; collision_data('$DATA')")
NDT=${NDT:-115.01564013805307} # bench_friction.py: the normal period over fix rolling/dt's recommended dt (NDT=50: bench_pair.py)
if [ "${WHAT#granular}" != "$WHAT" ]; then
  ARGS=(-in "$ROOT/benchmarks/granular_baseline.in" -var data "$DATA" -var ndt $NDT -var nsteps "$STEPS")
  # bench_friction.py's mapping (variant "all")
  [ "$WHAT" = granular ] && ARGS+=(-var tangential "mindlin NULL 0.0 2.255566896"
    -var rolling "rolling sds 0.9424777961 0.0 0.01333333333"
    -var twisting "twisting sds 1.408061827e-13 0.0 1.981479041e-08")
  FN=PairGranular::compute
else
  FR=on; [ "$WHAT" = ours-normal ] && FR=off
  ARGS=(-in "$ROOT/inputs/aggregate_collision.in" -var data "$DATA" -var ndt $NDT -var nsteps "$STEPS"
        -var friction $FR ${FOPT:+-var friction_options "$FOPT"} -var final "$OUT/final.dump" -var restart_out "$OUT/final.restart"
        -var energies "$OUT/e.txt" -var every "$STEPS")
  FN=PairJKRDT::compute
fi
cd "$OUT"
if [ "${NOVG:-0}" = 1 ]; then
  "$LMPDIR/lmp" -log "$OUT/log.lammps" -screen none "${ARGS[@]}"
else
  valgrind --tool=callgrind ${VGOPT:-} --callgrind-out-file="$OUT/cg.out" "$LMPDIR/lmp" -log "$OUT/log.lammps" \
    -screen none "${ARGS[@]}" > "$OUT/valgrind.txt" 2>&1
  callgrind_annotate --inclusive=yes "$OUT/cg.out" | grep -m1 "$FN"
fi
