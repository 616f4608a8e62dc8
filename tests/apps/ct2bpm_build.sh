#!/usr/bin/env bash
# ct2bpm build end to end on the phantom sample: outputs, summary, config file + overrides,
# same seed -> identical bytes, and bad input -> exit 2 with a message and no output left behind.
set -uo pipefail
bin=$1; dir=$2
rm -rf "$dir"; mkdir -p "$dir"
fail=0
run() {  # run NAME args...: expect success
  local name=$1; shift
  if ! "$bin" -q build --sample --packing.max_iterations 4000 "$@" > "$dir/$name.out" 2> "$dir/$name.err"; then
    echo "FAIL: build $* exited $?"; cat "$dir/$name.err"; fail=1
  fi
}
run a --out "$dir/a.h5" --json "$dir/a.json" --vdb "$dir/a.vdb" --seed 3
run b --out "$dir/b.h5" --json "$dir/b.json" --seed 3
run c --out "$dir/c.h5" --seed 4
for f in a.h5 a.xdmf a.json a.vdb b.h5 c.h5; do
  [ -s "$dir/$f" ] || { echo "FAIL: $f missing"; fail=1; }
done
cmp -s "$dir/a.h5" "$dir/b.h5" || { echo "FAIL: same seed, different structure files"; fail=1; }
cmp -s "$dir/a.h5" "$dir/c.h5" && { echo "FAIL: different seeds, identical structure files"; fail=1; }
# config file, overridden on the command line
cat > "$dir/cfg.toml" <<'TOML'
seed = 3
[bonding]
max_gap = "100um"
[normalize]
mode = "global"
TOML
run d --out "$dir/d.h5" --json "$dir/d.json" --config "$dir/cfg.toml" --max-gap 110um
python3 - "$dir" <<'PY' || fail=1
import json, sys
d = sys.argv[1]
a = json.load(open(f"{d}/a.json")); dd = json.load(open(f"{d}/d.json"))
assert a["particles"] > 100 and a["bonds"] > a["particles"], a
assert a["particles"] == a["carving"]["particles"] == a["packing"]["particles"] - a["carving"]["deleted"]
assert a["bonds"] == a["bonding"]["bonds"] - a["trimming"]["deleted"]
assert abs(a["packing"]["porosity"] - 0.36) < 0.005, a["packing"]
assert len(a["normalization"]["flux_before"]) == 3 and len(a["normalization"]["flux_after"]) == 3
assert a["surface"]["external_area_m2"] > 0
for k in ("hull", "packing", "carving", "bonding", "trimming", "normalization", "surface", "write"):
    assert k in a["seconds"], k
assert dd["normalization"]["mode"] == "global", dd["normalization"]
assert dd["seed"] == 3
# the override (110 um) wins over the file (100 um): more bonds than with 100 um, fewer than 130 um
assert dd["bonding"]["bonds"] < a["bonding"]["bonds"], (dd["bonding"], a["bonding"])
print("build ok:", a["particles"], "particles", a["bonds"], "bonds")
PY
# provenance in the file: HDF5 keeps attribute names and string values as plain bytes
for want in param.packing.radius param.bonding.max_gap source_sha256 phantom; do
  grep -aq "$want" "$dir/a.h5" || { echo "FAIL: '$want' not in the structure file"; fail=1; }
done
# SIGINT during the packing: exit 1, a message, nothing written
"$bin" -q build --sample --packing.contraction_rate 1e-8 --packing.max_iterations 100000000 \
  --out "$dir/int.h5" > /dev/null 2> "$dir/int.err" &
pid=$!
sleep 2
kill -INT $pid
wait $pid; rc=$?
if [ $rc -ne 1 ] || ! grep -q "interrupted" "$dir/int.err" || ls "$dir" | grep -q '^int\.\(h5\|xdmf\)'; then
  echo "FAIL: interrupted build (rc=$rc)"; cat "$dir/int.err"; ls "$dir"; fail=1
fi

expect2() {  # expect2 "what the message must mention" args...
  local want=$1; shift
  "$bin" -q build "$@" --out "$dir/x.h5" > "$dir/x.out" 2> "$dir/x.err"; local rc=$?
  if [ $rc -ne 2 ]; then echo "FAIL (rc=$rc, expected 2): $*"; cat "$dir/x.err"; fail=1; return; fi
  if ! grep -q -- "$want" "$dir/x.err"; then echo "FAIL (message lacks '$want'): $*"; cat "$dir/x.err"; fail=1; fi
  if ls "$dir" | grep -q -e '^x\.h5' -e '^x\.xdmf' -e '\.tmp'; then echo "FAIL: output left by: $*"; ls "$dir"; fail=1; fi
}
head -c 1000 /dev/zero > "$dir/zeros.raw"
expect2 "voxel size" --ct "$dir/zeros.raw" --raw-dims 10 10 10 --raw-type uint8
expect2 "solid" --ct "$dir/zeros.raw" --raw-dims 10 10 10 --raw-type uint8 --voxel-size 12um --threshold 5
expect2 "larger than the hull" --sample --radius 2mm
expect2 "porosity" --sample --porosity nan
expect2 "max_gap" --sample --max-gap nan
expect2 "target_mean_overlap" --sample --packing.target_mean_overlap -1
expect2 "normalize.mode" --sample --normalize.mode sometimes
printf '[packing]\nradiuss = 1\n' > "$dir/bad.toml"
expect2 "radiuss" --sample --config "$dir/bad.toml"
expect2 "missing.toml" --sample --config "$dir/missing.toml"
expect2 "missing.mha" --ct "$dir/missing.mha"
"$bin" -q build --sample --out "$dir/x.txt" > /dev/null 2> "$dir/x.err"; rc=$?
[ $rc -eq 2 ] && grep -q ".h5" "$dir/x.err" || { echo "FAIL: --out x.txt (rc=$rc)"; fail=1; }
exit $fail
