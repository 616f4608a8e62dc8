#!/usr/bin/env bash
# One device call for a coupled (mechanics + transport) scene on the CUDA backend: build bpm-run and
# the GPU/neighbour tests on the GPU machine (PELLETBPM_IMAGING=OFF: the imaging core still builds,
# so the in-run surface re-detection works there), run the tests, then run the scene until it ends
# or the call's deadline nears (SIGINT: bpm-run writes its checkpoint and summary). From the
# repository root, with .device-debs (TBB, OpenVDB, toml++ debs + unpack.sh) and a folder holding
# the CLI11 CMake package carried:
#   SCENE=data/scenes/devol-structure-1173K.toml STRUCTURE=s.h5 bash scripts/gpu-coupled.sh
# Env: OUT (./gpu-coupled-out), BUDGET_S (560: the whole call), CLI11_DIR, TESTS (the test programs), SKIP_TESTS=1,
# POST="cmd" (run after bpm-run with the results in $RUN_H5, e.g. a figure script).
# Writes $OUT/{build.log,tests.txt,run.txt,<stem>.history.csv}; the results file stays on the machine.
set -u
OUT=${OUT:-$PWD/gpu-coupled-out}
mkdir -p "$OUT"
T0=$(date +%s)
DEADLINE=$((T0 + ${BUDGET_S:-560}))
: "${SCENE:?SCENE=scene.toml}" "${STRUCTURE:?STRUCTURE=structure.h5}"
# shellcheck disable=SC1091
source .device-debs/unpack.sh > "$OUT/unpack.log" 2>&1 || { echo "unpack failed"; exit 1; }
# CLI11 and toml++ come from .device-debs (EXTRA_DEBS="libtomlplusplus-dev libtomlplusplus3 libcli11-dev"
# ../shared/gpu/fetch-debs.sh) through the prefix path, or CLI11_DIR names another CLI11 CMake package.
CLI_FLAG=""
[ -n "${CLI11_DIR:-}" ] && CLI_FLAG="-DCLI11_DIR=$CLI11_DIR"
# shellcheck disable=SC2086
cmake -S . -B build-gpu -G Ninja -DCMAKE_BUILD_TYPE=Release -DPELLETBPM_IMAGING=OFF -DPELLETBPM_BENCH=OFF \
  $CLI_FLAG $DEPS_CMAKE_FLAGS > "$OUT/configure.log" 2>&1 || { tail -20 "$OUT/configure.log"; exit 1; }
TESTS=${TESTS:-"test_cuda_backend test_cuda_transport test_neighbor test_area_provider test_transport_runs"}
[ -n "${SKIP_TESTS:-}" ] && TESTS=""
# shellcheck disable=SC2086
cmake --build build-gpu -j16 --target bpm-run $TESTS > "$OUT/build.log" 2>&1 || { grep -E "error" "$OUT/build.log" | head -30; exit 1; }
echo "built in $(($(date +%s) - T0)) s"
for t in $TESTS; do
  bin=$(find build-gpu/tests -name "$t" -type f | head -1)
  (cd "$(dirname "$bin")" && timeout 120 "./$t" --gtest_brief=1) > "$OUT/$t.log" 2>&1
  echo "$t: rc $? ($(grep -c '^\[  FAILED' "$OUT/$t.log") failed) $(grep -E '^\[  PASSED|tests ran' "$OUT/$t.log" | tr '\n' ' ')"
done | tee "$OUT/tests.txt"
RUN_H5=/tmp/gpu-coupled/$(basename "$SCENE" .toml).h5
mkdir -p /tmp/gpu-coupled
LEFT=$((DEADLINE - $(date +%s) - ${POST_S:-20}))
echo "bpm-run for at most $LEFT s"
timeout -s INT "$LEFT" build-gpu/apps/bpm-run --backend cuda --scene "$SCENE" --structure "$STRUCTURE" \
  --out "$RUN_H5" -q > "$OUT/run.txt" 2>&1
echo "bpm-run rc $?"
cat "$OUT/run.txt"
cp "${RUN_H5%.h5}.history.csv" "$OUT/" 2>/dev/null
export RUN_H5
[ -n "${POST:-}" ] && (eval "$POST") > "$OUT/post.log" 2>&1
echo "total $(($(date +%s) - T0)) s"
