#!/usr/bin/env bash
# bpm-run end to end: outputs and their layout (results.h5, .xdmf, .history.csv, summary), then
# SIGINT during a run (exit 0, a checkpoint in the file) and --restart from it (no --scene: the
# stored scene), whose history.csv must equal the uninterrupted run's byte for byte (the CSV holds
# round-trip numbers, so this is the bit-for-bit check across processes).
set -uo pipefail
bin=$1; src=$2; dir=$3
rm -rf "$dir"; mkdir -p "$dir"
fail=0
scenes=$src/data/scenes/validation
check() { if ! eval "$1"; then echo "FAIL: $2"; fail=1; fi; }

"$bin" -q --threads 1 --scene "$scenes/bond-modes-tension.toml" --out "$dir/t.h5" > "$dir/sum.txt" 2> "$dir/err.txt"
check '[ $? -eq 0 ]' "bond-modes-tension run failed: $(cat "$dir/err.txt")"
for f in t.h5 t.xdmf t.history.csv; do check "[ -s '$dir/$f' ]" "$f missing"; done
check "grep -q 'ns per bond-step' '$dir/sum.txt'" "summary lacks ns per bond-step: $(cat "$dir/sum.txt")"
check "grep -q 'energy balance' '$dir/sum.txt'" "summary lacks the energy balance"
check "grep -q 'stopped (end_time) at step 100' '$dir/sum.txt'" "summary lacks the stop reason and steps"
check "grep -q 'cpu backend, double precision' '$dir/sum.txt'" "summary lacks the backend and precision"
"$bin" -q --precision float --scene "$scenes/bond-modes-tension.toml" --out "$dir/f.h5" > "$dir/sum_f.txt" 2> "$dir/err_f.txt"
check '[ $? -eq 0 ]' "--precision float run failed: $(cat "$dir/err_f.txt")"
check "grep -q 'cpu backend, float precision' '$dir/sum_f.txt'" "float summary lacks the precision: $(cat "$dir/sum_f.txt")"
check "head -1 '$dir/t.history.csv' | grep -q '^time \[s\],step \[1\],kinetic_energy \[J\]'" "csv header"
check "[ \$(wc -l < '$dir/t.history.csv') -eq 3 ]" "csv rows (start and end expected)"
check "grep -q 't.h5:/snapshots/000001/particles/position' '$dir/t.xdmf'" "xdmf does not reference the snapshots"
check "grep -q 'TopologyType=\"Polyline\"' '$dir/t.xdmf'" "xdmf has no bonds"
check "! ls '$dir' | grep -q tmp-" "temporary left behind"

# Progress with an ETA on stderr (without -q).
"$bin" --scene "$scenes/bonded-lattice.toml" --out "$dir/ref.h5" > "$dir/sum_ref.txt" 2> "$dir/progress.txt"
check '[ $? -eq 0 ]' "lattice run failed"
check "grep -q 'ETA' '$dir/progress.txt'" "no progress/ETA on stderr"

# SIGINT half way, then continue: the continued history is the uninterrupted run's, byte for byte.
# interrupted_restart BACKEND PREFIX DELAY REFERENCE_HISTORY
interrupted_restart() {
  local backend=$1 p=$2 delay=$3 ref=$4
  "$bin" -q --backend "$backend" --scene "$scenes/bonded-lattice.toml" --out "$dir/${p}int.h5" \
    > "$dir/${p}sum_int.txt" 2> "$dir/${p}err_int.txt" &
  local pid=$!
  sleep "$delay"
  kill -INT $pid
  wait $pid; local rc=$?
  check "[ $rc -eq 0 ]" "[$backend] interrupted run exit $rc (expected 0): $(cat "$dir/${p}err_int.txt")"
  check "grep -q 'interrupted' '$dir/${p}err_int.txt'" "[$backend] no interruption notice (did the run end before the SIGINT?)"
  check "grep -q 'stopped (interrupted)' '$dir/${p}sum_int.txt'" "[$backend] summary lacks 'interrupted'"
  check "[ -s '$dir/${p}int.h5' ]" "[$backend] interrupted run left no results file"
  "$bin" -q --backend "$backend" --restart "$dir/${p}int.h5" --out "$dir/${p}cont.h5" > "$dir/${p}sum_cont.txt" 2> "$dir/${p}err_cont.txt"
  check '[ $? -eq 0 ]' "[$backend] restart failed: $(cat "$dir/${p}err_cont.txt")"
  check "grep -q 'stopped (max_steps) at step 100000' '$dir/${p}sum_cont.txt'" "[$backend] continued run did not reach the end"
  check "cmp -s '$ref' '$dir/${p}cont.history.csv'" "[$backend] continued history differs from the uninterrupted one"
}
interrupted_restart cpu "" 1.5 "$dir/ref.history.csv"

# --backend cuda: runs where a device exists, else exit 2 with a clear message.
"$bin" -q --backend cuda --scene "$scenes/bond-modes-tension.toml" --out "$dir/g.h5" > /dev/null 2> "$dir/err_g.txt"; rc=$?
if [ $rc -ne 0 ]; then
  check "[ $rc -eq 2 ]" "--backend cuda exit $rc"
  check "grep -q -e 'no CUDA backend' -e 'no usable CUDA device' '$dir/err_g.txt'" "--backend cuda message: $(cat "$dir/err_g.txt")"
else
  # on a GPU machine: the CUDA run's history agrees with the CPU run's, in double and in float
  # (same operations in the same order: relative 1e-9 of each column's scale)
  "$bin" -q --scene "$scenes/bond-modes-tension.toml" --out "$dir/c.h5" > /dev/null 2>&1
  "$bin" -q --scene "$scenes/bond-modes-tension.toml" --precision float --out "$dir/cf.h5" > /dev/null 2>&1
  "$bin" -q --backend cuda --precision float --scene "$scenes/bond-modes-tension.toml" --out "$dir/gf.h5" \
    > /dev/null 2> "$dir/err_gf.txt" || { echo "FAIL: cuda float run: $(cat "$dir/err_gf.txt")"; fail=1; }
  cat > "$dir/compare.py" << 'PY'
import csv, math, sys
a, b = (list(csv.DictReader(open(f))) for f in sys.argv[1:3])
assert len(a) == len(b) and a, (len(a), len(b))
worst = 0.0
for key in a[0]:
    xs = [float(r[key]) for r in a]; ys = [float(r[key]) for r in b]
    assert [math.isfinite(x) for x in xs] == [math.isfinite(y) for y in ys], key
    xs, ys = zip(*[(x, y) for x, y in zip(xs, ys) if math.isfinite(x)]) if any(map(math.isfinite, xs)) else ((0.0,), (0.0,))
    scale = max(abs(x) for x in xs) or 1.0
    worst = max(worst, max(abs(x - y) for x, y in zip(xs, ys)) / scale)
print(f"cuda vs cpu history ({sys.argv[3]}): worst column deviation {worst:.3g} of its scale")
assert worst < 1e-9, worst
PY
  python3 "$dir/compare.py" "$dir/c.history.csv" "$dir/g.history.csv" double || fail=1
  python3 "$dir/compare.py" "$dir/cf.history.csv" "$dir/gf.history.csv" float || fail=1
  # SIGINT + --restart on the GPU: the continued history is the uninterrupted CUDA run's, byte for byte.
  "$bin" -q --backend cuda --scene "$scenes/bonded-lattice.toml" --out "$dir/gref.h5" > /dev/null 2>&1
  interrupted_restart cuda g 1.0 "$dir/gref.history.csv"
fi
[ $fail -eq 0 ] && echo "bpm-run end to end: outputs, summary, progress, SIGINT + restart (identical history) all pass"
exit $fail
