#!/usr/bin/env bash
# Stamp-speed and mass-scaling study of the radial compression test (issue 10, Sect. 3.4): the
# compression scenes run on one devolatilized state at several platen speeds v and mass scalings S
# to 10 % strain, each against the slowest run (the reference); speed_study.py turns the histories
# into the error table (L2 of the force-strain curve, peak force, strain at the peak, broken bonds)
# and a plot. Quasi-static similarity: mass S m at speed v moves like mass m at v sqrt(S) (the
# contact and bond laws have no rate of their own; local damping is dimensionless), so the table is
# in v_eff = v sqrt(S) and pairs of runs with the same v_eff check that.
#   BPMRUN=build/ci/apps/bpm-run STATE=devol.h5:last OUT=out bash bench/compression/speed_study.sh
# Env: BACKEND (cpu|cuda), RUNS ("set:v_mm_s:S[:precision] ..."; default below; precision double
# (default), mixed or float: bpm-run --precision, the run named <set>-v<v>-S<S>-p<precision>), SCENES (data/scenes),
# DEADLINE (epoch seconds: runs not started by then are skipped, a running one is interrupted).
set -u
: "${BPMRUN:?BPMRUN=path/to/bpm-run}" "${STATE:?STATE=results.h5:last}" "${OUT:?OUT=folder}"
BACKEND=${BACKEND:-cpu}
SCENES=${SCENES:-data/scenes}
RUNS=${RUNS:-"A:2:1 A:5:1 A:10:1 A:20:1 A:50:1 A:100:1 A:200:1 A:500:1 A:2:100 A:0.1:40000 A:20:100 B:2:1 B:20:100 C:2:1 C:20:100"}
mkdir -p "$OUT"
declare -A FILE=([A]=compression.toml [B]=compression-drop.toml [C]=compression-kink.toml)
for r in $RUNS; do
  IFS=: read -r set v S prec <<< "$r"
  prec=${prec:-double}
  name="$set-v$v-S$S"
  [ "$prec" != double ] && name="$name-p$prec"
  # 0.3 mm per platen (10 % of the raw 6 mm diameter), 400 history rows, snapshots at both ends only.
  read -r T H vm < <(python3 -c "v=$v*1e-3; T=0.3e-3/v; print(repr(T), repr(T/400), repr(v))")
  sed -e "s/^end_time = .*/end_time = $T/" -e "s/^mass_scaling = .*/mass_scaling = $S/" \
      -e "s/^contact_impact_velocity = .*/contact_impact_velocity = $vm/" \
      -e "s/^velocity = \[0.02, /velocity = [$vm, /" -e "s/^velocity = \[-0.02, /velocity = [-$vm, /" \
      -e "s/^history_every_time = .*/history_every_time = $H/" -e "s/^snapshot_every_time = .*/snapshot_every_time = 0/" \
      "$SCENES/${FILE[$set]}" > "$OUT/$name.toml"
  grep -q "velocity = \[$vm, " "$OUT/$name.toml" || { echo "$name: platen speed not set"; exit 1; }
  left=$(( ${DEADLINE:-9999999999} - $(date +%s) ))
  [ "$left" -gt 5 ] || { echo "$name skipped (deadline)"; continue; }
  t0=$(date +%s.%N)
  timeout -s INT "$left" "$BPMRUN" -q --force --backend "$BACKEND" --precision "$prec" --scene "$OUT/$name.toml" --structure "$STATE" --out "$OUT/$name.h5" \
    > "$OUT/$name.txt" 2>&1
  rc=$?
  echo "$name rc $rc wall $(python3 -c "import time; print(round(time.time() - $t0, 2))") s: $(grep -E 'stopped' "$OUT/$name.txt" | head -1)"
done | tee "$OUT/runs.txt"
