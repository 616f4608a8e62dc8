#!/usr/bin/env bash
# The compression test's hand-over (docs/compression.md): a results snapshot as bpm-run's structure
# (--structure r.h5:last). Checked against the snapshot itself, computed here independently: the
# slice (particles within slice_length/2 of the mean z), the fragments of at least
# min_fragment_fraction, the physical masses (the first run's masses / its mass scaling), the intact
# bonds with their rest lengths ("structure") or force-free ("distance"), the platens set onto the
# specimen (wall.touch), the new history columns; bad references exit 2 with the file named.
set -uo pipefail
ct2bpm=$1; bpmrun=$2; src=$3; dir=$4
rm -rf "$dir"; mkdir -p "$dir"
fail=0
"$ct2bpm" -q mask --sample --out "$dir/mask.vdb" || { echo "FAIL: mask"; exit 1; }
"$ct2bpm" -q build --mask "$dir/mask.vdb" --packing.max_iterations 4000 --out "$dir/s.h5" || { echo "FAIL: build"; exit 1; }
# A first run with mass scaling 10 that breaks bonds: the demo compression, faster platens.
sed -e 's/^end_time = .*/end_time = 6e-5/' -e 's/^dt_fraction_of_critical = .*/dt_fraction_of_critical = 0.9\nmass_scaling = 10.0/' \
    -e 's/velocity = \[0.05,/velocity = [5.0,/' -e 's/velocity = \[-0.05,/velocity = [-5.0,/' \
    -e 's/^contact_impact_velocity = .*/contact_impact_velocity = 5.0/' -e 's/^normal_strength = .*/normal_strength = 3e6/' \
    -e '/^snapshot_fields = /d' "$src/data/scenes/demo-compression.toml" > "$dir/first.toml"
"$bpmrun" -q --scene "$dir/first.toml" --structure "$dir/s.h5" --out "$dir/r.h5" > /dev/null || { echo "FAIL: first run"; exit 1; }
for mode in distance structure; do
  sed -e 's/^end_time = .*/end_time = 0/' -e 's/^\[stop\]/[stop]\nmax_steps = 20/' -e "s/^rest_length = .*/rest_length = \"$mode\"/" \
      -e 's/^slice_length = .*/slice_length = 6e-4/' -e 's/^min_fragment_fraction = .*/min_fragment_fraction = 0.05/' \
      -e '/^snapshot_fields = /d' "$src/data/scenes/compression.toml" > "$dir/c-$mode.toml"
  "$bpmrun" -q --scene "$dir/c-$mode.toml" --structure "$dir/r.h5:last" --out "$dir/c-$mode.h5" > /dev/null ||
    { echo "FAIL: hand-over ($mode)"; fail=1; }
done
python3 - "$dir" <<'PY' || fail=1
import sys, csv
import h5py, numpy as np
d = sys.argv[1]
r = h5py.File(f"{d}/r.h5", "r")
last = sorted(r["snapshots"])[-1]
s = r[f"snapshots/{last}"]
x, rad, mass = s["particles/position"][:], s["particles/radius"][:], s["particles/mass"][:]
status, rest = s["bonds/status"][:], s["bonds/rest_length"][:]
pair = r["topology/bond_pair"][:]
assert (status != 0).sum() > 0, "the first run should break bonds"
# The slice and its fragments, here by a plain union-find.
zc = x[:, 2].mean()
inside = np.abs(x[:, 2] - zc) <= 0.5 * 6e-4
idx = np.flatnonzero(inside)
new = -np.ones(len(x), int); new[idx] = np.arange(len(idx))
intact = (status == 0) & inside[pair[:, 0]] & inside[pair[:, 1]]
parent = list(range(len(idx)))
def find(a):
    while parent[a] != a:
        parent[a] = parent[parent[a]]; a = parent[a]
    return a
for i, j in pair[intact]:
    a, b = find(new[i]), find(new[j])
    if a != b: parent[a] = b
roots = np.array([find(k) for k in range(len(idx))])
size = {q: (roots == q).sum() for q in set(roots)}
keep = idx[np.array([size[q] >= 0.05 * len(idx) for q in roots])]
assert 0 < len(keep) < len(x), (len(keep), len(x))
kept = set(keep.tolist())
bonds = [(i, j, rest[b]) for b, (i, j) in enumerate(pair) if status[b] == 0 and i in kept and j in kept]
for mode in ("distance", "structure"):
    c = h5py.File(f"{d}/c-{mode}.h5", "r")
    c0 = c["snapshots/000000"]
    assert c0["particles/position"].shape[0] == len(keep), (mode, c0["particles/position"].shape, len(keep))
    assert np.array_equal(c0["particles/position"][:], x[keep]), mode
    assert np.array_equal(c0["particles/radius"][:], rad[keep]), mode
    # Physical mass = first run's / 10, times this scene's mass scaling (100).
    assert np.allclose(c0["particles/mass"][:], mass[keep] / 10 * 100, rtol=1e-12), mode
    assert c["topology/bond_pair"].shape[0] == len(bonds), (mode, c["topology/bond_pair"].shape, len(bonds))
    rl = c0["bonds/rest_length"][:]
    xs = x[keep]; cp = c["topology/bond_pair"][:]
    if mode == "structure":
        assert np.allclose(rl, [b[2] for b in bonds], rtol=1e-15, atol=0), mode
    else:
        dist = np.linalg.norm(xs[cp[:, 1]] - xs[cp[:, 0]], axis=1)
        assert np.allclose(rl, dist, rtol=1e-12), mode
    # The platens touch the specimen: planes at its extreme particle surfaces along x.
    scene = c.attrs["scene"]; scene = scene.decode() if isinstance(scene, bytes) else scene
    pts = [float(l.split("[")[1].split(",")[0]) for l in scene.splitlines() if l.startswith("point = ")]
    assert abs(pts[0] - (xs[:, 0] - rad[keep]).min()) < 1e-15 and abs(pts[1] - (xs[:, 0] + rad[keep]).max()) < 1e-15, pts
    assert "touch" not in scene, "the resolved scene keeps the moved points, without touch"
    rows = list(csv.reader(open(f"{d}/c-{mode}.history.csv")))
    head = [h.split(" [")[0] for h in rows[0]]
    for k in ("wall0_displacement", "wall1_displacement", "contact_particle_fraction",
              "broken_bonds_per_contact_particle", "broken_bonds_per_other_particle"):
        assert k in head, k
    last_row = rows[-1]
    t = float(last_row[head.index("time")])
    assert abs(float(last_row[head.index("wall0_displacement")]) - 0.002 * t) < 1e-12, "platen displacement = v t"
    assert 0 <= float(last_row[head.index("contact_particle_fraction")]) <= 1
    assert "contact_force" in c0["particles"], "snapshots carry the contact force"
print("compression hand-over: %d of %d particles, %d bonds kept" % (len(keep), len(x), len(bonds)))
PY
# external_area = "detect" on a slice: its cut faces receive area that the structure's own areas
# (found on the whole pellet) do not have.
for mode in detect structure; do
  sed -e 's/^end_time = .*/end_time = 0.02/' -e "s/^external_area = .*/external_area = \"$mode\"/" \
      -e 's/^slice_length = .*/slice_length = 6e-4/' -e 's/^snapshot_every_time = .*/snapshot_every_time = 0/' \
      "$src/data/scenes/demo-devol.toml" > "$dir/d-$mode.toml"
  "$bpmrun" -q --scene "$dir/d-$mode.toml" --structure "$dir/s.h5" --out "$dir/d-$mode.h5" > /dev/null ||
    { echo "FAIL: devol slice ($mode)"; fail=1; }
done
python3 - "$dir" <<'PY' || fail=1
import sys, h5py
d = sys.argv[1]
a = {m: h5py.File(f"{d}/d-{m}.h5", "r")["history/external_area"][0] for m in ("detect", "structure")}
assert a["detect"] > 1.2 * a["structure"] > 0, a
print("detected slice area %.3g m^2 vs the structure's %.3g m^2" % (a["detect"], a["structure"]))
PY
bin=$bpmrun
# shellcheck source=tests/apps/expect2.sh
source "$(dirname "$0")/expect2.sh"
expect2 "r.h5" "snapshots" -- --scene "$dir/c-distance.toml" --structure "$dir/r.h5:77" --out "$dir/x.h5"
expect2 "missing.h5" "names its snapshot" -- --scene "$dir/c-distance.toml" --structure "$dir/missing.h5:last" --out "$dir/x.h5"
python3 - "$dir" <<'PY'
import sys, h5py
d = sys.argv[1]
with h5py.File(f"{d}/r.h5", "r") as a, h5py.File(f"{d}/slim.h5", "w") as b:
    for k in ("topology", "snapshots"):
        a.copy(k, b)
    for k, v in a.attrs.items(): b.attrs[k] = v
    for s in b["snapshots"]: del b[f"snapshots/{s}/bonds/rest_length"]
PY
expect2 "slim.h5" "bonds/rest_length" "rest_length = \"distance\"" -- --scene "$dir/c-structure.toml" --structure "$dir/slim.h5:last" --out "$dir/x.h5"
sed -e 's/^slice_length = .*/slice_length = 1e-9/' "$dir/c-distance.toml" > "$dir/thin.toml"
expect2 "slice_length" -- --scene "$dir/thin.toml" --structure "$dir/r.h5:last" --out "$dir/x.h5"
[ -e "$dir/x.h5" ] && { echo "FAIL: x.h5 left behind by a failed run"; fail=1; }
[ $fail -eq 0 ] && echo "compression hand-over: all cases pass"
exit $fail
