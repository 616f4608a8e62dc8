#!/usr/bin/env bash
# porecompare end to end on the phantom sample (structure and a results snapshot), the metrics'
# contract, the raw structure's porosity = ct2bpm's own count in the same hull, and bad input ->
# exit 2 with the file / option named and no metrics.json left behind.
set -uo pipefail
ct2bpm=$1; bpmrun=$2; pc=$3; src=$4; dir=$5
rm -rf "$dir"; mkdir -p "$dir"
fail=0
"$ct2bpm" -q mask --sample --out "$dir/mask.vdb" || { echo "FAIL: mask"; exit 1; }
"$ct2bpm" -q build --mask "$dir/mask.vdb" --packing.max_iterations 4000 --out "$dir/s.h5" --json "$dir/s.json" ||
  { echo "FAIL: build"; exit 1; }
sed -e 's/^end_time = .*/end_time = 2e-5/' "$src/data/scenes/demo-compression.toml" > "$dir/scene.toml"
"$bpmrun" -q --scene "$dir/scene.toml" --structure "$dir/s.h5" --out "$dir/r.h5" > /dev/null || { echo "FAIL: bpm-run"; exit 1; }
"$pc" -q --mask "$dir/mask.vdb" --structure "$dir/s.h5" --out "$dir/a" || { echo "FAIL: porecompare --structure"; fail=1; }
"$pc" -q --mask "$dir/mask.vdb" --results "$dir/r.h5" --snapshot 0 --out "$dir/b" || { echo "FAIL: porecompare --results"; fail=1; }
"$pc" -q --mask "$dir/mask.vdb" --structure "$dir/s.h5" --model-hull ct --out "$dir/c" || { echo "FAIL: porecompare --model-hull ct"; fail=1; }
python3 - "$dir" <<'PY' || fail=1
import json, sys
d = sys.argv[1]
a, b, c, s = (json.load(open(f)) for f in (f"{d}/a/metrics.json", f"{d}/b/metrics.json", f"{d}/c/metrics.json", f"{d}/s.json"))
keys = ["porosity_ct", "porosity_model", "porosity_model_with_particle_porosity", "open_porosity_ct",
        "open_porosity_model", "dice_pores"]
for m in (a, b):
    for k in keys:
        assert 0 <= m[k] <= 1, (k, m[k])
    assert m["open_porosity_ct"] <= m["porosity_ct"] and m["open_porosity_model"] <= m["porosity_model"]
    for side in ("ct", "model"):
        p = m[f"pore_sizes_{side}"]
        assert p["voxels"] > 0 and 0 < p["d10_m"] <= p["d50_m"] <= p["d90_m"], p
        assert abs(sum(p["volume_fraction"]) - 1) < 1e-9
    assert len(m["ct_sha256"]) in (0, 64) and len(m["model_sha256"]) == 64
# Fragments: the raw structure is one piece or more; the size distribution counts every particle.
for m in (a, b):
    f = m["fragments"]
    assert f["count"] >= 1 and 0 < f["largest_fraction"] <= 1, f
    assert sum(e["particles"] * e["fragments"] for e in f["size_distribution"]) == s["particles"], f
# The raw structure in ct2bpm's hull: the same count as ct2bpm's own (porosity_in_hull.structure).
assert c["model_hull"] == "ct" and c["model_hull_voxels"] == c["hull_voxels"] == c["dice_voxels"], c
assert abs(c["porosity_model"] - s["porosity_in_hull"]["structure"]) < 1e-9, (c["porosity_model"], s["porosity_in_hull"])
# In its own hull (the default) the raw structure, packed into the CT's hull, has nearly the same
# volume (the phantom sample: 7.7 % less, as the outermost spheres stay inside the CT's hull) and
# fewer pores (the gaps between those spheres and the CT's hull are outside its own hull).
assert a["model_hull"] == "own" and abs(a["model_hull_voxels"] / a["hull_voxels"] - 1) < 0.1, a["model_hull_voxels"]
assert a["porosity_model"] < c["porosity_model"], (a["porosity_model"], c["porosity_model"])
assert a["dice_voxels"] <= min(a["hull_voxels"], a["model_hull_voxels"])
# Snapshot 0 of a run is the structure (no particle porosity yet): the same numbers.
for k in keys:
    assert abs(a[k] - b[k]) < 1e-12, (k, a[k], b[k])
# The run in r.h5 is a compression (platens closing in): its force-displacement block and CSV.
assert "compression" not in a and "compression" in b, "compression block only for a results file with moving platens"
cb = b["compression"]
# (2e-5 s: the platens, 4 um off, have not touched yet: zero force)
assert 1e-3 < cb["raw_diameter_m"] < 1e-2 and cb["final_strain"] > 0 and cb["peak_force_N"] >= 0, cb
assert 0 <= cb["final_broken_fraction"] <= 1 and 0 <= cb["contact_particle_fraction_end"] <= 1, cb
import csv as _csv, h5py
rows = list(_csv.reader(open(f"{d}/b/force_displacement.csv")))
with h5py.File(f"{d}/r.h5", "r") as f:
    n = f["history/time"].shape[0]
    w0, w1 = f["history/wall0_displacement"][-1], f["history/wall1_displacement"][-1]
assert rows[0][0] == "strain" and len(rows) == n + 1, (len(rows), n)
assert abs(float(rows[-1][0]) - (w0 + w1) / cb["raw_diameter_m"]) < 1e-8, rows[-1]
# report.html: self-contained (no external references), SVG plots, PNG slices that decode.
import re, base64, zlib, struct
for sub, svgs in (("a", 3), ("b", 7)):
    html = open(f"{d}/{sub}/report.html").read()
    assert html.count("<svg") >= svgs, (sub, html.count("<svg"))
    assert not re.search(r'(src|href)="(?!data:)', html), "external reference in the report"
    imgs = re.findall(r"data:image/png;base64,([A-Za-z0-9+/=]+)", html)
    assert len(imgs) == 4, len(imgs)
    for b64 in imgs:
        png = base64.b64decode(b64)
        assert png[:8] == b"\x89PNG\r\n\x1a\n"
        w, h = struct.unpack(">II", png[16:24])
        p, idat = 8, b""
        while p < len(png):
            n = struct.unpack(">I", png[p:p + 4])[0]
            t, data = png[p + 4:p + 8], png[p + 8:p + 8 + n]
            assert zlib.crc32(t + data) & 0xffffffff == struct.unpack(">I", png[p + 8 + n:p + 12 + n])[0], t
            idat += data if t == b"IDAT" else b""
            p += 12 + n
        assert len(zlib.decompress(idat)) == h * (3 * w + 1)
print("porecompare: structure and snapshot agree; porosity CT %.4f model %.4f" % (a["porosity_ct"], a["porosity_model"]))
PY
bin=$pc
# shellcheck source=tests/apps/expect2.sh
source "$(dirname "$0")/expect2.sh"
expect2 "--structure" "--results" -- --mask "$dir/mask.vdb" --out "$dir/x"
expect2 "exactly one" -- --mask "$dir/mask.vdb" --structure "$dir/s.h5" --results "$dir/r.h5" --out "$dir/x"
expect2 "missing.h5" -- --mask "$dir/mask.vdb" --results "$dir/missing.h5" --out "$dir/x"
expect2 "--snapshot 99" "snapshots" -- --mask "$dir/mask.vdb" --results "$dir/r.h5" --snapshot 99 --out "$dir/x"
expect2 "--snapshot" "'last'" -- --mask "$dir/mask.vdb" --results "$dir/r.h5" --snapshot first --out "$dir/x"
expect2 "s.h5" "voxel_size" -- --cylinder 1mm,2mm --voxel-size 30um --structure "$dir/s.h5" --out "$dir/x"
: > "$dir/afile"
expect2 "--out" "not a folder" -- --mask "$dir/mask.vdb" --structure "$dir/s.h5" --out "$dir/afile"
expect2 "metrics.json" "exists; pass --force" -- --mask "$dir/mask.vdb" --structure "$dir/s.h5" --out "$dir/a"
[ -e "$dir/x/metrics.json" ] && { echo "FAIL: metrics.json left behind by a failed run"; fail=1; }
[ $fail -eq 0 ] && echo "porecompare: all cases pass"
exit $fail
