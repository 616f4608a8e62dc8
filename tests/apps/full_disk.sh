#!/usr/bin/env bash
# A full disk (issue 11): every output of every program is written under a temporary name, each
# write checked, the file synced, and only then renamed. A write that fails ends the program with
# exit 2 and a message naming the output; nothing is left under the final name, and no temporary.
# The full disk is a file-size limit (ulimit -f with SIGXFSZ ignored: every write beyond it fails
# with EFBIG, as a full disk fails with ENOSPC, on any machine and without root). The programs'
# libraries are the cases worth checking: ITK's MetaImage and NIfTI writers and OpenVDB's file
# writer report nothing on a failed write, and HDF5 1.10 crashes at exit after a failed close.
set -uo pipefail
ct2bpm=$1; bpmrun=$2; pc=$3; src=$4; dir=$5
rm -rf "$dir"; mkdir -p "$dir/in" "$dir/out"
fail=0
out="$dir/out"

# Inputs, written without a limit.
"$ct2bpm" -q phantom --sample --out "$dir/in/ct.mha" || { echo "FAIL: phantom"; exit 1; }
"$ct2bpm" -q mask --ct "$dir/in/ct.mha" --out "$dir/in/mask.vdb" || { echo "FAIL: mask"; exit 1; }
"$ct2bpm" -q build --mask "$dir/in/mask.vdb" --packing.max_iterations 2000 --out "$dir/in/s.h5" || { echo "FAIL: build"; exit 1; }

# limited KB NAME CMD...: the command under a file-size limit of KB kilobytes must exit 2 naming
# NAME and leave the output folder empty.
limited() {
  local kb=$1 name=$2; shift 2
  rm -rf "$out"; mkdir -p "$out"
  ( trap '' XFSZ; ulimit -f "$kb"; exec "$@" ) > "$dir/stdout.txt" 2> "$dir/err.txt"
  local rc=$?
  if [ $rc -ne 2 ]; then
    echo "FAIL: [$name, ${kb} KB] exit $rc (expected 2): $(tail -c 400 "$dir/err.txt")"; fail=1
  elif ! grep -q "$out/" "$dir/err.txt"; then
    echo "FAIL: [$name, ${kb} KB] message does not name the output: $(cat "$dir/err.txt")"; fail=1
  fi
  if [ -n "$(ls -A "$out")" ]; then
    echo "FAIL: [$name, ${kb} KB] left files behind: $(ls -A "$out" | tr '\n' ' ')"; fail=1
  fi
}

# ct2bpm phantom: the sample is 4.8 MB of voxels in every format.
for f in ct.mha ct.mhd ct.nrrd ct.nii ct.nii.gz ct.tif; do
  limited 100 "phantom $f" "$ct2bpm" -q phantom --sample --out "$out/$f"
done
# a limit inside the header's first block and one near the end of the data
limited 1 "phantom .mha header" "$ct2bpm" -q phantom --sample --out "$out/ct.mha"
limited 4700 "phantom .mha tail" "$ct2bpm" -q phantom --sample --out "$out/ct.mha"
# ct2bpm mask (OpenVDB, 1.4 MB) with its JSON summary
limited 200 "mask .vdb" "$ct2bpm" -q mask --ct "$dir/in/ct.mha" --out "$out/m.vdb" --json "$out/m.json"
# ct2bpm build (HDF5 + XDMF sidecar)
limited 8 "build .h5" "$ct2bpm" -q build --mask "$dir/in/mask.vdb" --packing.max_iterations 2000 --out "$out/s.h5"
# bpm-run (results.h5 written during the run, then the sidecars)
for kb in 16 100 300; do
  limited $kb "bpm-run" "$bpmrun" -q --scene "$src/data/scenes/validation/bonded-lattice.toml" --out "$out/r.h5"
done
# porecompare (metrics.json, report.html with images)
limited 2 "porecompare" "$pc" -q --mask "$dir/in/mask.vdb" --structure "$dir/in/s.h5" --out "$out/cmp"
# metrics.json (~20 kB) fits, report.html (~290 kB) does not: neither is left
limited 100 "porecompare report" "$pc" -q --mask "$dir/in/mask.vdb" --structure "$dir/in/s.h5" --out "$out/cmp"
# With no limit the same commands succeed (the limit, not the command, made them fail).
rm -rf "$out"; mkdir -p "$out"
"$ct2bpm" -q phantom --sample --out "$out/ct.nii.gz" && "$ct2bpm" -q mask --ct "$out/ct.nii.gz" --out "$out/m.vdb" &&
  "$bpmrun" -q --scene "$src/data/scenes/validation/bonded-lattice.toml" --out "$out/r.h5" > /dev/null ||
  { echo "FAIL: the commands fail without a limit too"; fail=1; }
[ $fail -eq 0 ] && echo "full disk: every output refused with exit 2, named, nothing left behind"
exit $fail
