#!/usr/bin/env bash
# pelletbpm end to end on the phantom sample: every stage runs once; a second call finds every stage
# up to date; a changed scene reruns that run and what reads it, nothing upstream; --dry-run says
# so and runs nothing; SIGINT during a run stops it at a checkpoint and the next call resumes it,
# with the same history as an uninterrupted run (the CPU restart is bit for bit); bad study files
# exit 2 naming the file and the key.
set -uo pipefail
pb=$1; src=$2; dir=$3
rm -rf "$dir"; mkdir -p "$dir"
fail=0
sed -e 's/^end_time = .*/end_time = 0.3/' "$src/data/scenes/demo-devol.toml" > "$dir/devol.toml"
sed -e 's/^end_time = .*/end_time = 0.01/' "$src/data/scenes/compression.toml" > "$dir/comp.toml"
cat > "$dir/study.toml" <<TOML
name = "test"
[input]
phantom = "sample"
[structure]
packing = { max_iterations = 4000 }
[[run]]
name = "devol"
scene = "devol.toml"
[[run]]
name = "compression"
scene = "comp.toml"
from = "devol:last"
TOML
"$pb" "$dir/study.toml" --out "$dir/a" > "$dir/1.txt" || { echo "FAIL: first call"; cat "$dir/1.txt"; exit 1; }
[ "$(grep -c 'running' "$dir/1.txt")" -eq 6 ] || { echo "FAIL: expected 6 stages run"; cat "$dir/1.txt"; fail=1; }
for f in 01-mask/mask.vdb 02-structure/structure.h5 03-run-devol/results.h5 04-run-compression/results.h5 \
         05-compare-devol/report.html 06-compare-compression/force_displacement.csv; do
  [ -s "$dir/a/$f" ] || { echo "FAIL: $f missing"; fail=1; }
done
"$pb" "$dir/study.toml" --out "$dir/a" > "$dir/2.txt" || fail=1
[ "$(grep -c 'up to date' "$dir/2.txt")" -eq 6 ] || { echo "FAIL: second call reran something"; cat "$dir/2.txt"; fail=1; }
sed -i 's/^end_time = .*/end_time = 0.012/' "$dir/comp.toml"
"$pb" "$dir/study.toml" --out "$dir/a" --dry-run > "$dir/3.txt" || fail=1
grep -q "^04-run-compression *to run" "$dir/3.txt" && grep -q "^06-compare-compression *to run" "$dir/3.txt" &&
  [ "$(grep -c 'up to date' "$dir/3.txt")" -eq 4 ] || { echo "FAIL: dry run plan"; cat "$dir/3.txt"; fail=1; }
grep -q '"state": "complete"' "$dir/a/04-run-compression/stage.json" || { echo "FAIL: the dry run changed a stage"; fail=1; }
"$pb" -q "$dir/study.toml" --out "$dir/a" || fail=1
"$pb" "$dir/study.toml" --out "$dir/a" --dry-run | grep -c "up to date" | grep -qx 6 || { echo "FAIL: not up to date after the rerun"; fail=1; }
# SIGINT in the devolatilization (2 s of heating: ~2 s of wall time), then resume.
sed -i 's/^end_time = .*/end_time = 3.0/' "$dir/devol.toml"
cp -r "$dir/a" "$dir/b"
timeout -s INT 1.2 "$pb" "$dir/study.toml" --out "$dir/a" > "$dir/4.txt" 2>&1
grep -q '"state": "interrupted"' "$dir/a/03-run-devol/stage.json" || { echo "FAIL: no interrupted stage"; cat "$dir/4.txt"; fail=1; }
"$pb" "$dir/study.toml" --out "$dir/a" > "$dir/5.txt" || fail=1
grep -q "03-run-devol *resuming" "$dir/5.txt" || { echo "FAIL: not resumed"; cat "$dir/5.txt"; fail=1; }
"$pb" -q "$dir/study.toml" --out "$dir/b" || fail=1  # uninterrupted
cmp -s <(tail -n +2 "$dir/a/03-run-devol/results.history.csv") <(tail -n +2 "$dir/b/03-run-devol/results.history.csv") ||
  { echo "FAIL: the resumed history differs from the uninterrupted one"; fail=1; }
# A sweep: two tasks (seed and bed temperature), run locally two at a time, then aggregated.
cat > "$dir/table.csv" <<CSV
structure.seed, run.devol.thermal.bed_temperature
1, 1073
2, 1173
CSV
sed -i 's/^end_time = .*/end_time = 0.3/' "$dir/devol.toml"
PELLETBPM=$pb JOBS=2 bash "$src/scripts/sweep-local.sh" "$dir/study.toml" "$dir/table.csv" "$dir/s" \
  --metric devol.core_temperature --by run.devol.thermal.bed_temperature > "$dir/6.txt" 2>&1 || { echo "FAIL: sweep"; cat "$dir/6.txt"; fail=1; }
python3 - "$dir" <<'PY' || fail=1
import csv, glob, json, os, sys
d = sys.argv[1]
tasks = sorted(glob.glob(f"{d}/s/task-*/task.json"))
assert len(tasks) == 2, tasks
vals = [json.load(open(t))["values"] for t in tasks]
assert sorted(v["structure.seed"] for v in vals) == ["1", "2"], vals
for t in tasks:
    v = json.load(open(t))["values"]
    scene = open(os.path.join(os.path.dirname(t), "03-run-devol", "scene.toml")).read()
    assert "bed_temperature = %s" % v["run.devol.thermal.bed_temperature"] in scene.replace(".0\n", "\n"), scene[:400]
    cmd = json.load(open(os.path.join(os.path.dirname(t), "02-structure", "stage.json")))["command"]
    assert "--seed %s" % v["structure.seed"] in cmd, cmd
rows = list(csv.DictReader(open(f"{d}/s/aggregate.csv")))
assert [r["task_id"] for r in rows] == ["0", "1"], rows
assert all(float(r["devol.mass_ratio"]) > 0 for r in rows) and rows[0]["devol.porosity_model"], rows[0].keys()
assert open(f"{d}/s/aggregate.svg").read().startswith("<svg")
print("sweep: 2 tasks, aggregate columns", len(rows[0]))
PY
"$pb" "$dir/study.toml" --out "$dir/s" --sweep "$dir/table.csv" --task-id 1 | grep -c "up to date" | grep -qx 6 ||
  { echo "FAIL: a finished sweep task is not up to date"; fail=1; }
# Bad study files.
bin=$pb
# shellcheck source=tests/apps/expect2.sh
source "$(dirname "$0")/expect2.sh"
expect2 "missing.toml" -- "$dir/missing.toml"
printf 'name = "x"\nrunz = 1\n' > "$dir/bad1.toml"
expect2 "bad1.toml" "runz" -- "$dir/bad1.toml" --out "$dir/x"
printf '[[run]]\nname = "r"\nscene = "nope.toml"\n' > "$dir/bad2.toml"
expect2 "bad2.toml" "run[0]" "nope.toml" -- "$dir/bad2.toml" --out "$dir/x"
printf '[[run]]\nname = "r"\nscene = "devol.toml"\nfrom = "q:last"\n' > "$dir/bad3.toml"
expect2 "bad3.toml" "from = 'q:last'" -- "$dir/bad3.toml" --out "$dir/x"
printf '[[run]]\nname = "r"\nscnee = "devol.toml"\n' > "$dir/bad5.toml"
expect2 "bad5.toml" "scnee" -- "$dir/bad5.toml" --out "$dir/x"
printf '[input]\nphantom = "huge"\n' > "$dir/bad4.toml"
expect2 "bad4.toml" "phantom" -- "$dir/bad4.toml" --out "$dir/x"
expect2 "--task-id 5" "2 rows" -- "$dir/study.toml" --out "$dir/x" --sweep "$dir/table.csv" --task-id 5
printf 'run.nosuch.time.end_time\n1\n' > "$dir/badsweep.csv"
expect2 "badsweep.csv" "nosuch" -- "$dir/study.toml" --out "$dir/x" --sweep "$dir/badsweep.csv" --task-id 0
[ -e "$dir/x" ] && { echo "FAIL: a refused study left an output folder"; fail=1; }
[ $fail -eq 0 ] && echo "pelletbpm: all cases pass"
exit $fail
