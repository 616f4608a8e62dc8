#!/usr/bin/env bash
# Builds the libFuzzer targets with clang + ASan + UBSan (build/fuzz; solver and structure readers,
# no imaging/CUDA) and runs each for SECONDS (60) on a copy of its corpus in tests/fuzz/corpus/.
# Findings (crash-*, leak-*, timeout-*, oom-* inputs) are left in build/fuzz/findings/<target>/;
# exit 1 if any. Usage: scripts/fuzz.sh [target ...]   (default: scene structure results ct_headers)
set -uo pipefail
cd "$(dirname "$0")/.."
secs=${SECONDS_PER_TARGET:-60}
targets=("$@")
[ $# -eq 0 ] && targets=(scene structure results ct_headers)
cmake -S . -B build/fuzz -G Ninja -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DPELLETBPM_FUZZ=ON -DPELLETBPM_IMAGING=OFF -DPELLETBPM_CUDA=OFF -DPELLETBPM_TESTS=OFF -DPELLETBPM_BENCH=OFF \
  > build-fuzz-configure.log 2>&1 || { tail -20 build-fuzz-configure.log; exit 2; }
rm -f build-fuzz-configure.log
cmake --build build/fuzz --target $(printf 'fuzz_%s ' "${targets[@]}") || exit 2
found=0
bin=$PWD/build/fuzz/tests/fuzz
for t in "${targets[@]}"; do
  work=$PWD/build/fuzz/corpus/$t; out=$PWD/build/fuzz/findings/$t
  rm -rf "$work" "$out"; mkdir -p "$work" "$out"
  cp tests/fuzz/corpus/"$t"/* "$work"/
  # -rss_limit_mb: an input that makes a reader allocate without bound is a finding (oom-*).
  (cd "$out" && ASAN_OPTIONS=detect_leaks=1 "$bin/fuzz_$t" -max_total_time="$secs" -rss_limit_mb=2048 -timeout=10 \
      -print_final_stats=1 "$work" > run.log 2>&1)
  n=$(find "$out" -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' | wc -l)
  echo "fuzz_$t: $(grep -E '^stat::number_of_executed_units' "$out/run.log" | awk '{print $2}') runs in ${secs} s, corpus $(ls "$work" | wc -l) inputs, $n findings ($out)"
  [ "$n" -gt 0 ] && found=1
done
exit $found
