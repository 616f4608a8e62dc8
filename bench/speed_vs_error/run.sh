#!/usr/bin/env bash
# Speed against error of the structural devolatilization (issue 12's trade-off table): a reduced
# pellet of the 1173 K structural run (data/scenes/devol-structure-1173K.toml on a 3 mm x 3 mm
# cylinder, ~1,500 particles / ~10,000 bonds) run to full conversion with one setting changed at a
# time against a converged reference (double, a quarter of the critical step, mass scaling 1e5, a
# quarter of the transport limit, the surface re-detected every 0.5 s). analyze.py turns the runs
# into the table (JSON + SVG).
#   BPMRUN=build/release/apps/bpm-run BACKEND=cpu|cuda STRUCTURE=cyl3.h5 OUT=out/sve JOBS=4 \
#     bash bench/speed_vs_error/run.sh
# then (here, with porecompare for the porosity): python3 bench/speed_vs_error/analyze.py OUT MASK.vdb PORECOMPARE --ref ref|ref6
# END_TIME (s, default 120: the run stops at full conversion) shortens a smoke test.
# The structure: ct2bpm mask --cylinder 1.5mm,3mm --out cyl3.vdb && ct2bpm build --mask cyl3.vdb --out cyl3.h5
set -euo pipefail
: "${BPMRUN:?}" "${STRUCTURE:?}" "${OUT:?}"
BACKEND=${BACKEND:-cpu}; JOBS=${JOBS:-2}
SRC=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$OUT"
# name  dt_fraction_of_critical  mass_scaling  thermal.dt_fraction_of_limit  surface_update_interval  precision
# RUNSET=mechanics (default): precision, mechanical step and mass scaling against `ref`;
# RUNSET=transport: the transport step and the surface re-detection interval against `ref6` (the
# reference at mass scaling 1e6, within 0.1 % of ref on every metric and 3x cheaper), and the
# shipped scene's settings.
if [ "${RUNSET:-mechanics}" = transport ]; then
cat > "$OUT/runs.txt" <<'RUNS'
ref6 0.25 1e6 0.25 0.5 double
th0.5 0.25 1e6 0.5 0.5 double
th0.9 0.25 1e6 0.9 0.5 double
surf2 0.25 1e6 0.25 2.0 double
surf8 0.25 1e6 0.25 8.0 double
shipped 0.5 1e6 0.9 2.0 double
RUNS
else
cat > "$OUT/runs.txt" <<'RUNS'
ref 0.25 1e5 0.25 0.5 double
float 0.25 1e5 0.25 0.5 float
dt0.5 0.5 1e5 0.25 0.5 double
dt0.9 0.9 1e5 0.25 0.5 double
ms1e6 0.25 1e6 0.25 0.5 double
ms1e7 0.25 1e7 0.25 0.5 double
RUNS
fi
while read -r name dt ms th surf prec; do
  sed -e "s/^dt_fraction_of_critical = .*/dt_fraction_of_critical = $dt/" -e "s/^mass_scaling = .*/mass_scaling = $ms/" \
      -e "s/^dt_fraction_of_limit = .*/dt_fraction_of_limit = $th/" -e "s/^surface_update_interval = .*/surface_update_interval = $surf/" \
      -e 's/^snapshot_every_time = .*/snapshot_every_time = 1000.0/' -e 's/^history_every_time = .*/history_every_time = 0.05/' \
      -e '/^snapshot_fields = /,/\]$/d' -e "s/^end_time = .*/end_time = ${END_TIME:-120.0}/" \
      -e 's/^\[output\]/[output]\nsnapshot_precision = "float"\nsnapshot_fields = ["rest_length", "porosity", "char_fraction", "fragment"]/' \
      "$SRC/data/scenes/devol-structure-1173K.toml" > "$OUT/$name.toml"
  echo "$name $prec"
done < "$OUT/runs.txt" | xargs -P "$JOBS" -L 1 bash -c '
  name=$0; prec=$1
  /usr/bin/time -f "%e" -o "'"$OUT"'/$name.wall" "'"$BPMRUN"'" -q --force --backend "'"$BACKEND"'" --precision "$prec" \
    --scene "'"$OUT"'/$name.toml" --structure "'"$STRUCTURE"'" --out "'"$OUT"'/$name.h5" > "'"$OUT"'/$name.txt" 2>&1 ||
    echo "run $name failed: $(tail -3 "'"$OUT"'/$name.txt")"
  echo "$name done in $(cat "'"$OUT"'/$name.wall") s"'
