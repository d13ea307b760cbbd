#!/usr/bin/env bash
# MPI: `mpirun -np 2 haulsim sweep` gives one file equal to a single-process sweep in
# /design and /results, also when runs fail (then it exits 3 after the merge, like a
# single process). Registered when built with -DHAULSIM_WITH_MPI=ON.
# Usage: bash tests/cli/mpi_test.sh BUILD/haulsim SOURCE_DIR
set -u
B=$(realpath "$1"); SRC=$(realpath "$2")
D=$(mktemp -d "${TMPDIR:-/tmp}/haulsim_mpi.XXXXXX"); trap 'rm -rf "$D"' EXIT
cd "$D" || exit 2
cat > s.toml <<EOT
scenario = "$SRC/studies/emergency_stop/dp.toml"
set = ["solver.max_time_s=60", "solver.output_interval_s=5"]
seed = 9
design = "sobol"
samples = 6
outputs = ["max_buff_force", "max_draft_force", "stopping_distance", "max_brake_delay"]
[[parameter]]
path = "draft_gears.MT2.slack_mm"
min = 5.0
max = 25.0
[[parameter]]
path = "consist.layout"
values = ["2L+108W+2L", "2L+54W+2L+54W"]
EOT
"$B" sweep s.toml -o one.h5 -q --threads 2 || { echo "FAIL single-process sweep"; exit 1; }
# running MPI as root needs --allow-run-as-root; 2 ranks on 2 cores may need --oversubscribe
mpirun --allow-run-as-root --oversubscribe -np 2 "$B" sweep s.toml -o mpi.h5 --threads 1 -q \
  || { echo "FAIL mpirun sweep"; exit 1; }
ls mpi.h5.rank* > /dev/null 2>&1 && { echo "FAIL the rank part files were left behind"; exit 1; }
# without -q: rank 0 merges the parts itself, so no rank tells the user to merge them
mpirun --allow-run-as-root --oversubscribe -np 2 "$B" sweep s.toml -o mpi2.h5 --threads 1 2> merr.txt \
  || { echo "FAIL mpirun sweep (not quiet)"; cat merr.txt; exit 1; }
grep -q "join the parts with" merr.txt && { echo "FAIL a rank says to join the parts with haulsim merge"; cat merr.txt; exit 1; }
grep -q "rank 0 merges the parts" merr.txt || { echo "FAIL no rank says that rank 0 merges the parts"; cat merr.txt; exit 1; }
echo "PASS mpirun: no rank asks for a merge that rank 0 makes"
/usr/bin/python3 - <<'PY'
import sys, h5py, numpy as np
a, b = h5py.File("one.h5", "r"), h5py.File("mpi.h5", "r")
ok = np.array_equal(a["design/values"][:], b["design/values"][:])
ok &= np.array_equal(a["runs/status"][:], b["runs/status"][:])
ok &= list(a["design/layout"][:]) == list(b["design/layout"][:])
for k in a["results"]:
    ok &= np.array_equal(a["results"][k][:], b["results"][k][:], equal_nan=True)
print("PASS mpirun -np 2 equals one process" if ok else "FAIL mpirun -np 2 differs from one process")
sys.exit(0 if ok else 1)
PY
[ $? -eq 0 ] || exit 1

# failed runs on two ranks: every part is complete, so rank 0 merges, reports the
# failures by reason and the command exits 3 (as a single process does)
cat > f.toml <<EOT
scenario = "$SRC/studies/emergency_stop/dp.toml"
set = ["solver.max_time_s=20", "solver.output_interval_s=5"]
seed = 3
design = "grid"
outputs = ["max_buff_force", "stopping_distance"]
[[parameter]]
path = "draft_gears.MT2.buff.mu_static"
distribution = "discrete"
values = [0.35, 0.40, 0.45, 0.50, 0.55]
[[parameter]]
path = "solver.max_abs_acceleration_mps2"
distribution = "discrete"
values = [0.001, 1000.0]
[[parameter]]
path = "draft_gears.MT2.buff.wedge_angle_deg"
distribution = "discrete"
values = [24.0]
EOT
"$B" sweep f.toml -o fone.h5 -q --threads 2 2> /dev/null
rc=$?; [ $rc -eq 3 ] || { echo "FAIL single-process sweep with failed runs exits $rc, not 3"; exit 1; }
mpirun --allow-run-as-root --oversubscribe -np 2 "$B" sweep f.toml -o fmpi.h5 --threads 1 -q 2> ferr.txt
rc=$?
[ $rc -eq 3 ] || { echo "FAIL mpirun sweep with failed runs exits $rc, not 3"; cat ferr.txt; exit 1; }
[ -e fmpi.h5 ] || { echo "FAIL no merged file"; exit 1; }
ls fmpi.h5.rank* > /dev/null 2>&1 && { echo "FAIL the rank part files were left behind"; exit 1; }
grep -q "^merge: 8 of 10 runs failed:" ferr.txt && grep -q "^  6 runs (first: " ferr.txt && grep -q "^  2 runs (runs " ferr.txt \
  || { echo "FAIL no failure report by reason"; cat ferr.txt; exit 1; }
[ "$(grep -c "runs failed:" ferr.txt)" = 1 ] || { echo "FAIL the failures are reported more than once"; cat ferr.txt; exit 1; }
/usr/bin/python3 - <<'PY'
import sys, h5py, numpy as np
a, b = h5py.File("fone.h5", "r"), h5py.File("fmpi.h5", "r")
ok = np.array_equal(a["runs/status"][:], b["runs/status"][:])
ok &= list(a["runs/message"][:]) == list(b["runs/message"][:])
for k in a["results"]:
    ok &= np.array_equal(a["results"][k][:], b["results"][k][:], equal_nan=True)
ok &= int(b["statistics/max_buff_force/n"][()]) == 2
print("PASS mpirun -np 2 with failed runs equals one process, exit 3" if ok else "FAIL mpirun -np 2 with failed runs differs")
sys.exit(0 if ok else 1)
PY
