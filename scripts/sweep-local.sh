#!/usr/bin/env bash
# Runs every task of a sweep on this machine, JOBS at a time (xargs -P), then aggregates:
#   scripts/sweep-local.sh study.toml table.csv [OUT] [--metric COL --by COL]
# Env: JOBS (2), PELLETBPM (build/release/apps/pelletbpm). Threads per task: the study's
# [[run]] options = { threads = N } (bpm-run --threads).
# The same tasks on a cluster: docs/examples/sweep.slurm (one Slurm array task per row).
set -euo pipefail
study=$1; table=$2; out=${3:-}
shift 2; [ -n "$out" ] && shift
pb=${PELLETBPM:-build/release/apps/pelletbpm}
jobs=${JOBS:-2}
rows=$(grep -cv '^\s*\(#\|$\)' "$table"); rows=$((rows - 1))
[ "$rows" -ge 1 ] || { echo "sweep-local: $table has no rows" >&2; exit 2; }
outArgs=(); [ -n "$out" ] && outArgs=(--out "$out")
echo "sweep-local: $rows tasks of $study, $jobs at a time" >&2
seq 0 $((rows - 1)) | xargs -P "$jobs" -I{} "$pb" -q "$study" "${outArgs[@]}" --sweep "$table" --task-id {}
base=${out:-$(sed -n 's/^out *= *"\(.*\)"/\1/p' "$study")}
[ -n "$base" ] || base=out/$(sed -n 's/^name *= *"\(.*\)"/\1/p' "$study")
"$pb" --aggregate "$base" "$@"
