#!/usr/bin/env bash
# bpm-run bad input: exit code 2, a message naming the file and the field (and what was expected),
# and no output file (nor a temporary) left behind; also --restart with another --precision than the
# checkpoint's.
set -uo pipefail
bin=$1; src=$2; dir=$3
rm -rf "$dir"; mkdir -p "$dir"
fail=0
good=$src/data/scenes/validation/hertz-impact.toml
# shellcheck source=tests/apps/expect2.sh
source "$(dirname "$0")/expect2.sh"
# A copy of a good scene with one line replaced: variant NAME 'sed expression'.
variant() { sed -e "$2" "$good" > "$dir/$1.toml"; }

expect2 "missing.toml" "--scene" -- --scene "$dir/missing.toml" --out "$dir/r.h5"
variant typo 's/^restitution = 1.0/restitusion = 1.0/'
expect2 "typo.toml" "contact.particle.restitusion" "unknown key" "restitution" -- --scene "$dir/typo.toml" --out "$dir/r.h5"
variant nan_e 's/^youngs_modulus = 160e6/youngs_modulus = nan/'
expect2 "nan_e.toml" "particle_material[0].youngs_modulus" "nan" "finite number > 0" -- --scene "$dir/nan_e.toml" --out "$dir/r.h5"
variant neg_r '0,/^radius = 130e-6/s//radius = -130e-6/'
expect2 "neg_r.toml" "particle[0].radius" "> 0" -- --scene "$dir/neg_r.toml" --out "$dir/r.h5"
variant big_dt 's/^dt = 4.5e-9/dt = 1e-5/'
expect2 "big_dt.toml" "time.dt" "critical" "allow_above_critical" -- --scene "$dir/big_dt.toml" --out "$dir/r.h5"
expect2 "missing_structure.h5" "structure" -- --scene "$good" --structure "$dir/missing_structure.h5" --out "$dir/r.h5"
printf 'not hdf5' > "$dir/junk_structure.h5"
expect2 "junk_structure.h5" -- --scene "$good" --structure "$dir/junk_structure.h5" --out "$dir/r.h5"
printf '[time\n' > "$dir/syntax.toml"
expect2 "syntax.toml" "line 1" -- --scene "$dir/syntax.toml" --out "$dir/r.h5"
expect2 "--out" ".h5" -- --scene "$good" --out "$dir/r.txt"
expect2 "--out" "does not exist" -- --scene "$good" --out "$dir/no/such/dir/r.h5"
expect2 "missing_restart.h5" "--restart" -- --restart "$dir/missing_restart.h5" --out "$dir/r.h5"
expect2 "--nonsense" -- --scene "$good" --out "$dir/r.h5" --nonsense
expect2 "--precision" "half" -- --scene "$good" --out "$dir/r.h5" --precision half
# --restart keeps the precision of its checkpoint: another one given is refused.
if "$bin" -q --precision float --scene "$good" --out "$dir/float_run.h5" > "$dir/float_run.txt" 2>&1; then
  expect2 "--precision double" "float_run.h5" "ran in precision float" -- \
    --restart "$dir/float_run.h5" --precision double --out "$dir/r.h5"
else
  echo "FAIL: the float run for the restart case failed: $(cat "$dir/float_run.txt")"; fail=1
fi
# Conversion scenes: a thermal step above its stability limit, moisture outside [0, 1), an unknown law.
sp=$src/data/scenes/validation/single-particle-1173K.toml
sed -e 's/^dt = 2e-4/dt = 1.0/' "$sp" > "$dir/thermal_dt.toml"
expect2 "thermal_dt.toml" "thermal.dt" "stability limit" "allow_above_limit" -- --scene "$dir/thermal_dt.toml" --out "$dir/r.h5"
sed -e 's/^moisture_fraction = 0.08/moisture_fraction = 1.2/' "$sp" > "$dir/moisture.toml"
expect2 "moisture.toml" "thermal.moisture_fraction" "[0, 1)" -- --scene "$dir/moisture.toml" --out "$dir/r.h5"
sed -e 's/^heat_capacity = "table1"/heat_capacity = "dulong-petit"/' "$sp" > "$dir/law.toml"
expect2 "law.toml" "thermal.heat_capacity" "table1" -- --scene "$dir/law.toml" --out "$dir/r.h5"
sed -e 's/^convection = 550.0/convection = -550.0/' "$sp" > "$dir/neg_h.toml"
expect2 "neg_h.toml" "thermal.convection" ">= 0" -- --scene "$dir/neg_h.toml" --out "$dir/r.h5"
ds=$src/data/scenes/devol-structure-1173K.toml
sed -e 's/^surface_update_broken_fraction = 0.01/surface_update_broken_fraction = 1.5/' "$ds" > "$dir/frac.toml"
expect2 "frac.toml" "thermal.surface_update_broken_fraction" "[0, 1]" -- --scene "$dir/frac.toml" --out "$dir/r.h5"
sed -e 's/^surface_update_broken_fraction = 0.01/surface_update_broken_fraction = 0.01\nsurface_update_broken_bonds = 100/' "$ds" > "$dir/both.toml"
expect2 "both.toml" "thermal.surface_update_broken_fraction" "not both" -- --scene "$dir/both.toml" --out "$dir/r.h5"
cp "$good" "$dir/self.toml"
expect2 "--out" "would overwrite the --structure file" -- --scene "$dir/self.toml" --structure "$dir/self.h5" --out "$dir/self.h5"
expect2 "--out" -- --scene "$good"
# A block this machine cannot hold is refused from the scene, before a particle is made.
printf 'format_version = 1\n[physics]\nmechanics = true\n[[particle_material]]\nname = "wood"\n[[block]]\nsize = [1000, 1000, 1000]\nradius = 130e-6\nspacing = 262e-6\nbond_radius = 60e-6\n[time]\ndt = 1e-9\nend_time = 1e-6\n' > "$dir/huge_block.toml"
expect2 "huge_block.toml" "block[0].size" "this machine has" -- --scene "$dir/huge_block.toml" --out "$dir/r.h5"
# A step that never reaches the end (the history would grow by ~100 MB/s) and a wall normal whose
# length overflows (it normalized to zero) are refused.
sed -e 's/^dt = 4.5e-9/dt = 1e-300/' "$good" > "$dir/tiny_dt.toml"
expect2 "tiny_dt.toml" "time.dt = 1e-300" "stop.max_steps" -- --scene "$dir/tiny_dt.toml" --out "$dir/r.h5"
sed -e 's/^normal = \[1.0, 0.0, 0.0\]/normal = [0.0, 0.0, 1e200]/' "$src/data/scenes/demo-compression.toml" > "$dir/wall.toml"
expect2 "wall.toml" "wall[0].normal" "finite length" -- --scene "$dir/wall.toml" --structure "$src/data/structures/cylinder-R3mm-L15mm.h5" --out "$dir/r.h5"
# --help states the defaults (exit 0).
"$bin" --help > "$dir/help.txt" 2>&1 || { echo "FAIL: --help exit code"; fail=1; }
grep -qF -- "=cpu" "$dir/help.txt" && grep -qF -- "--force" "$dir/help.txt" || { echo "FAIL: --help lacks defaults or --force"; fail=1; }
# An existing output (or a sidecar of it) is not replaced without --force (issue 11), nor a device.
"$bin" -q --scene "$good" --out "$dir/once.h5" > /dev/null 2>&1 || { echo "FAIL: good scene did not run"; fail=1; }
expect2 "once.h5" "exists; pass --force" -- --scene "$good" --out "$dir/once.h5"
if ! "$bin" -q --force --scene "$good" --out "$dir/once.h5" > /dev/null 2> "$dir/err.txt"; then
  echo "FAIL: --force did not replace the output: $(cat "$dir/err.txt")"; fail=1
fi
touch "$dir/side.history.csv"
expect2 "side.history.csv" "exists; pass --force" -- --scene "$good" --out "$dir/side.h5"
rm -f "$dir/side.history.csv" "$dir"/once.*
if ls "$dir" | grep -q -e '\.tmp-' -e '^r\.' ; then echo "FAIL: output left behind: $(ls "$dir")"; fail=1; fi
[ $fail -eq 0 ] && echo "bpm-run bad input: all cases exit 2 with file and field named, nothing left behind"
exit $fail
