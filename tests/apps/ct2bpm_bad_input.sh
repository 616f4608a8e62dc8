#!/usr/bin/env bash
# Bad input: exit code 2, a message naming the file/field, and no output file left behind.
set -uo pipefail
bin=$1; dir=$2
rm -rf "$dir"; mkdir -p "$dir"
fail=0
# shellcheck source=tests/apps/expect2.sh
source "$(dirname "$0")/expect2.sh"
expect2 "missing.mha" -- mask --ct "$dir/missing.mha" --out "$dir/m.vdb"
printf 'garbage' > "$dir/bad.raw"
expect2 "voxel size" -- mask --ct "$dir/bad.raw" --raw-dims 10 10 10 --raw-type uint8 --out "$dir/m.vdb"
expect2 "bad.raw" -- mask --ct "$dir/bad.raw" --raw-dims 10 10 10 --raw-type uint8 --voxel-size 12um --out "$dir/m.vdb"
printf 'not a vdb' > "$dir/junk.vdb"
expect2 "junk.vdb" -- surface --mask "$dir/junk.vdb"
expect2 "threshold" -- mask --sample --threshold nan --out "$dir/m.vdb"
expect2 "5um" -- surface --sample --probe-diameter -5um
expect2 "voxel" -- phantom --sample --voxel-size -1um --out "$dir/p.mha"
expect2 "out" -- mask --sample --out "$dir/m.txt"
expect2 "--nonsense" -- mask --nonsense --out "$dir/m.vdb"
# NRRD whose spacings are nan (ITK would read 1 mm): refused; --voxel-size overrides it.
{ printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nspacings: nan nan nan\nencoding: raw\n\n'; head -c 32 /dev/zero; head -c 32 /dev/zero | tr '\000' '\002'; } > "$dir/nan.nrrd"
expect2 "spacings 'nan nan nan'" -- mask --ct "$dir/nan.nrrd" --out "$dir/m.vdb"
if ! "$bin" -q mask --ct "$dir/nan.nrrd" --voxel-size 12um --threshold 1 --out "$dir/nan-ok.vdb" > /dev/null 2> "$dir/err.txt"; then
  echo "FAIL: nan spacings with --voxel-size: $(cat "$dir/err.txt")"; fail=1
fi
rm -f "$dir/nan-ok.vdb"
# Inputs ITK's readers hang on or zero-fill (issue 11): each refused from its header.
{ printf 'ObjectType = Image\nNDims = -3\nDimSize = 8 8 8\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n'; head -c 512 /dev/zero; } > "$dir/nd.mha"
expect2 "NDims = -3" -- mask --ct "$dir/nd.mha" --out "$dir/m.vdb"
printf 'ObjectType = Image\nNDims = 3\nDimSize = 8 8 8\nElementSpacing = 0.012 0.012 0.012\nElementType = MET_UCHAR\nHeaderSize = 400\nElementDataFile = my data.raw\n' > "$dir/hs.mhd"
head -c 512 /dev/zero > "$dir/my data.raw"
expect2 "my data.raw: holds 112 bytes" -- mask --ct "$dir/hs.mhd" --out "$dir/m.vdb"
rm -f "$dir/fifo.mha"; mkfifo "$dir/fifo.mha"
expect2 "not a regular file" -- mask --ct "$dir/fifo.mha" --out "$dir/m.vdb"
# Outputs: an existing file only with --force; never a device (as root the rename would replace it).
"$bin" -q phantom --sample --out "$dir/keep.mha" > /dev/null 2>&1 || { echo "FAIL: phantom --sample"; fail=1; }
expect2 "keep.mha': exists; pass --force" -- phantom --sample --out "$dir/keep.mha"
"$bin" -q --force phantom --sample --out "$dir/keep.mha" > /dev/null 2> "$dir/err.txt" || { echo "FAIL: --force: $(cat "$dir/err.txt")"; fail=1; }
expect2 "not a regular file" -- --force phantom --sample --out "$dir/keep.mha" --json /dev/null
rm -f "$dir/keep.mha"
# Parameters that ask for more than the machine has are refused with the estimate, before allocating.
expect2 "below the voxel size" -- build --cylinder 1mm,1mm --radius 2um --out "$dir/s.h5"
expect2 "this machine has" -- build --cylinder 20mm,40mm --out "$dir/s.h5"
# A TIFF whose page list loops (found by scripts/fuzz.sh): refused at once (it took 15 s of
# walking 10^7 pages before the directory offsets were remembered).
start=$(date +%s)
expect2 "tiff-page-loop.tif" "loop in its page list" -- mask --ct "$(dirname "$0")/../fuzz/findings/tiff-page-loop.tif" --out "$dir/m.vdb"
[ $(( $(date +%s) - start )) -le 3 ] || { echo "FAIL: the looping TIFF took more than 3 s"; fail=1; }
"$bin" mask --help > "$dir/help.txt" 2>&1 || { echo "FAIL: mask --help exit code"; fail=1; }
grep -qF -- "--raw-header UINT=0" "$dir/help.txt" || { echo "FAIL: mask --help lacks its defaults"; fail=1; }
if ls "$dir" | grep -q -e '\.tmp-' -e '^m\.vdb$' -e '^p\.mha$'; then echo "FAIL: partial output left: $(ls "$dir")"; fail=1; fi
exit $fail
