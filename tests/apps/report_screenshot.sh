#!/usr/bin/env bash
# porecompare's report.html rendered by headless Chromium (scripts/screenshot-report.py): the page
# is drawn, with its SVG plots and its embedded PNG slices.
set -uo pipefail
ct2bpm=$1; pc=$2; src=$3; dir=$4
rm -rf "$dir"; mkdir -p "$dir"
"$ct2bpm" -q mask --sample --out "$dir/mask.vdb" || { echo "FAIL: mask"; exit 1; }
"$ct2bpm" -q build --mask "$dir/mask.vdb" --packing.max_iterations 4000 --out "$dir/s.h5" || { echo "FAIL: build"; exit 1; }
"$pc" -q --mask "$dir/mask.vdb" --structure "$dir/s.h5" --out "$dir/compare" || { echo "FAIL: porecompare"; exit 1; }
python3 "$src/scripts/screenshot-report.py" "$dir/compare/report.html" "$dir/report.png" --height 3000
