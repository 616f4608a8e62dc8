#!/usr/bin/env bash
# docs/examples/generator.toml lists every generator parameter at its default: ct2bpm accepts it
# (unknown keys exit 2) and builds exactly the structure of no config at all (every dataset equal).
set -uo pipefail
ct2bpm=$1; src=$2; dir=$3
rm -rf "$dir"; mkdir -p "$dir"
"$ct2bpm" -q build --sample --config "$src/docs/examples/generator.toml" --packing.max_iterations 4000 \
  --out "$dir/a.h5" || { echo "FAIL: the example config was refused"; exit 1; }
"$ct2bpm" -q build --sample --packing.max_iterations 4000 --out "$dir/b.h5" || { echo "FAIL: build"; exit 1; }
python3 - "$dir" <<'PY'
import sys, h5py, numpy as np
d = sys.argv[1]
def datasets(path):
    out = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda n, o: out.__setitem__(n, o[...]) if isinstance(o, h5py.Dataset) else None)
    return out
a, b = datasets(f"{d}/a.h5"), datasets(f"{d}/b.h5")
assert sorted(a) == sorted(b) and a, (sorted(a), sorted(b))
for k in a:
    assert np.array_equal(a[k], b[k]), k
print("generator example: %d datasets identical to the default build" % len(a))
PY
