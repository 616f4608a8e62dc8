#!/usr/bin/env bash
# One-call check of the CUDA backend on the H100 machine (docs/solver-gpu.md). From the repository
# root, with .device-debs/ carried (it is git-ignored):
#   bash scripts/gpu-check.sh
# Stages: unpack deps -> configure -> build -j16 -> the CPU-vs-GPU test alone -> ctest -L 'gpu|solver'
# -> GPU bench -> CPU bench (16 threads) -> summary. A failed stage never stops the later ones; each
# stage gets a timeout taken from one overall deadline (default 470 s, CHECK_BUDGET_S to change)
# so the whole run ends within ~8 minutes. Logs and JSON go to $OUT (./gpu-check-out without it).
# SKIP="precision cpu" leaves out the precision study and the CPU benchmark.
set -u
OUT=${OUT:-$PWD/gpu-check-out}
mkdir -p "$OUT"
T0=$(date +%s)
DEADLINE=$((T0 + ${CHECK_BUDGET_S:-470}))
STATUS_FILE="$OUT/status.txt"
: > "$STATUS_FILE"
status() { printf '%-14s %-8s %s\n' "$1" "$2" "${3:-}" | tee -a "$STATUS_FILE"; }
# budget LIMIT RESERVE: seconds for a stage: at most LIMIT, leaving RESERVE for the later stages.
budget() {
  local left=$((DEADLINE - $(date +%s) - $2))
  [ "$left" -gt "$1" ] && left=$1
  [ "$left" -lt 10 ] && left=10
  echo "$left"
}
elapsed() { echo $(($(date +%s) - T0)); }

# 1. dependencies (TBB, CLI11, ... as Debian packages unpacked into /tmp/deps)
if [ -f .device-debs/unpack.sh ]; then
  # shellcheck disable=SC1091
  source .device-debs/unpack.sh > "$OUT/unpack.log" 2>&1 && status unpack ok || status unpack FAILED "see unpack.log"
else
  status unpack FAILED ".device-debs/unpack.sh missing (carry .device-debs)"
fi
DEPS_CMAKE_FLAGS=${DEPS_CMAKE_FLAGS:-}

# 2. configure (Ninja when present)
GEN="-G Ninja"
command -v ninja > /dev/null 2>&1 || { GEN=""; echo "ninja not found: default generator" | tee -a "$OUT/configure.log"; }
# shellcheck disable=SC2086
if timeout "$(budget 120 330)" cmake -S . -B build-gpu $GEN -DCMAKE_BUILD_TYPE=Release -DPELLETBPM_IMAGING=OFF \
  $DEPS_CMAKE_FLAGS >> "$OUT/configure.log" 2>&1; then
  status configure ok "$(elapsed) s"
else
  status configure FAILED "see configure.log (tail below)"
  tail -15 "$OUT/configure.log"
fi
grep -q "PelletBPM: nvcc not found" "$OUT/configure.log" && status cuda FAILED "configure did not find nvcc"

# 3. build: keep going past failures so that the other targets still build
if [ "$GEN" = "-G Ninja" ]; then KEEP="-k 0"; else KEEP="-k"; fi
# shellcheck disable=SC2086
if timeout "$(budget 300 200)" cmake --build build-gpu -j16 -- $KEEP > "$OUT/build.log" 2>&1; then
  status build ok "$(elapsed) s"
else
  status build FAILED "see build.log (errors below)"
  grep -E "error|FAILED" "$OUT/build.log" | head -25
fi
for t in tests/solver/test_cuda_backend bench/solver/bench_gpu_step bench/solver/bench_cpu_step bench/solver/bench_precision; do
  [ -x "build-gpu/$t" ] && status "  $(basename $t)" built || status "  $(basename $t)" MISSING
done
nvidia-smi --query-gpu=name,memory.total,clocks.max.sm,clocks.max.mem --format=csv > "$OUT/nvidia-smi.csv" 2>&1 || true

# 4a. the CPU-vs-GPU test alone first (its printed error figures are the numbers to report)
if [ -x build-gpu/tests/solver/test_cuda_backend ]; then
  if timeout "$(budget 150 200)" build-gpu/tests/solver/test_cuda_backend > "$OUT/test_cuda_backend.log" 2>&1; then
    status cpu-vs-gpu ok "$(grep -c '^\[       OK' "$OUT/test_cuda_backend.log") passed, $(grep -c '^\[  SKIPPED' "$OUT/test_cuda_backend.log") skipped"
  else
    status cpu-vs-gpu FAILED "rc $?; see test_cuda_backend.log"
  fi
  grep -E "^(prime|200 steps|float|pulled)|Failure|Expected|Which is|rc=" "$OUT/test_cuda_backend.log" | head -30
fi

# 4b. ctest, labels gpu and solver
if [ -d build-gpu ]; then
  timeout "$(budget 200 120)" ctest --test-dir build-gpu -L 'gpu|solver' --output-on-failure -j8 --timeout 150 \
    > "$OUT/ctest.log" 2>&1
  rc=$?
  summary=$(grep -E "tests passed|tests failed" "$OUT/ctest.log" | tail -1)
  [ "$rc" -eq 0 ] && status ctest ok "$summary" || status ctest FAILED "rc $rc: ${summary:-no summary (timeout?)}"
  grep -E "^\s+[0-9]+ - .*\((Failed|Timeout|Not Run|SEGFAULT|Subprocess)" "$OUT/ctest.log" | head -20
fi

# 5. benchmarks
if [ -x build-gpu/bench/solver/bench_gpu_step ]; then
  timeout "$(budget 120 150)" build-gpu/bench/solver/bench_gpu_step > "$OUT/bench_gpu.json" 2> "$OUT/bench_gpu.err" \
    && status bench-gpu ok || status bench-gpu FAILED "rc $?; see bench_gpu.err"
else
  status bench-gpu SKIPPED "not built"
fi
if [ -x build-gpu/bench/solver/bench_gpu_step ]; then
  timeout "$(budget 90 50)" build-gpu/bench/solver/bench_gpu_step --plates --side 52 --bond-fraction 0.9 --repeats 5 \
    > "$OUT/bench_gpu_compression.json" 2> "$OUT/bench_gpu_compression.err" \
    && status bench-gpu-cmp ok || status bench-gpu-cmp FAILED "rc $?; see bench_gpu_compression.err"
fi
skip() { case " ${SKIP:-} " in *" $1 "*) return 0 ;; esac; return 1; }  # SKIP="precision cpu"
if [ -x build-gpu/bench/solver/bench_precision ] && ! skip precision; then
  timeout "$(budget 90 30)" build-gpu/bench/solver/bench_precision --side 31 --steps 2000 \
    > "$OUT/bench_precision.json" 2> "$OUT/bench_precision.err" \
    && status precision ok || status precision FAILED "rc $?; see bench_precision.err"
fi
if [ -x build-gpu/bench/solver/bench_cpu_step ] && ! skip cpu; then
  timeout "$(budget 90 10)" build-gpu/bench/solver/bench_cpu_step --threads 16 --steps 30 > "$OUT/bench_cpu.json" \
    2> "$OUT/bench_cpu.err" && status bench-cpu ok || status bench-cpu FAILED "rc $?; see bench_cpu.err"
else
  status bench-cpu SKIPPED "$(skip cpu && echo 'SKIP=cpu' || echo 'not built')"
fi

# 5a. per-kernel profile (PROFILE=1): Nsight Compute on two warm steps of the benchmark block, both
# precisions, clocks as found; duration and DRAM bytes per kernel.
if [ "${PROFILE:-0}" = 1 ] && command -v ncu > /dev/null && [ -x build-gpu/bench/solver/bench_gpu_step ]; then
  # 2 kernels per step (bond loads, gather), 3 with pair loads (when pairs are listed)
  for prec in float double; do
    timeout "$(budget 90 20)" ncu --clock-control none --launch-skip 150 --launch-count 8 \
      --metrics gpu__time_duration.sum,dram__bytes_read.sum,dram__bytes_write.sum --csv \
      build-gpu/bench/solver/bench_gpu_step --steps 80 --repeats 1 --precision $prec \
      > "$OUT/ncu_$prec.csv" 2> "$OUT/ncu_$prec.err" && status "ncu $prec" ok || status "ncu $prec" FAILED "see ncu_$prec.err"
  done
  python3 - "$OUT" << 'PY' || true
import csv, io, os, sys, collections
out = sys.argv[1]
for prec in ("float", "double"):
    path = os.path.join(out, f"ncu_{prec}.csv")
    if not os.path.exists(path): continue
    text = open(path).read()
    start = text.find('"ID"')
    if start < 0: print(prec, "no ncu table"); continue
    rows = list(csv.DictReader(io.StringIO(text[start:])))
    agg = collections.OrderedDict()
    for r in rows:
        name = r["Kernel Name"].split("(")[0].split("<")[0][-40:]
        a = agg.setdefault(name, {"n": 0, "t": 0.0, "rd": 0.0, "wr": 0.0})
        v = float(r["Metric Value"].replace(",", ""))
        unit = r["Metric Unit"]
        scale = {"ns": 1e-3, "nsecond": 1e-3, "us": 1.0, "usecond": 1.0, "ms": 1e3, "msecond": 1e3, "byte": 1, "Kbyte": 1e3, "Mbyte": 1e6, "Gbyte": 1e9}.get(unit, 1.0)
        m = r["Metric Name"]
        if m == "gpu__time_duration.sum": a["t"] += v * scale; a["n"] += 1
        elif m == "dram__bytes_read.sum": a["rd"] += v * scale
        elif m == "dram__bytes_write.sum": a["wr"] += v * scale
    print(f"ncu {prec}: kernel, launches, us per launch, MB per launch (read+write), GB/s")
    tot = 0.0
    for k, a in agg.items():
        n = max(a["n"], 1); t = a["t"] / n; mb = (a["rd"] + a["wr"]) / n / 1e6
        tot += t
        print(f"  {k:<40} {a['n']:>3} {t:>9.2f} {mb:>9.2f} {mb / max(t, 1e-9) * 1e3:>8.0f}")
    print(f"  kernel time per step (one launch of each): {tot:.2f} us")
PY
fi

# 6. summary
echo
echo "================ gpu-check summary ($(elapsed) s) ================"
cat "$STATUS_FILE"
python3 - "$OUT" << 'PY' || { echo "(python3 unavailable: raw JSON follows)"; cat "$OUT"/bench_*.json 2>/dev/null; }
import json, sys, os
out = sys.argv[1]
def load(name):
    try:
        with open(os.path.join(out, name)) as f:
            return json.load(f)
    except Exception as e:
        return {"error": str(e)}
g, c, gc, pr = load("bench_gpu.json"), load("bench_cpu.json"), load("bench_gpu_compression.json"), load("bench_precision.json")
print(f"device: {g.get('device', '?')}   particles {g.get('particles', c.get('particles', '?'))}   "
      f"bonds {g.get('bonds', c.get('bonds', '?'))}   memcpy d2d {g.get('memcpy_d2d_GBps', float('nan')):.0f} GB/s")
print(f"{'backend':<14}{'ms/step':>10}{'ns/bond-step':>14}{'GB/s':>9}{'of memcpy':>11}{'syncs/step':>12}")
for tag in ("double", "float"):
    if f"{tag}_ms_per_step" in g:
        print(f"{'gpu ' + tag:<14}{g[tag + '_ms_per_step']:>10.4f}{g[tag + '_ns_per_bond_step']:>14.4f}"
              f"{g[tag + '_achieved_GBps']:>9.0f}{100 * g[tag + '_fraction_of_memcpy']:>10.0f}%"
              f"{g[tag + '_host_syncs_per_step']:>12.2f}")
if "ms_per_step" in c:
    print(f"{'cpu double':<14}{c['ms_per_step']:>10.3f}{c['ns_per_bond_step']:>14.3f}{'':>9}{'':>11}{'':>12}"
          f"   ({c.get('threads', '?')} threads)")
if "error" in g: print("gpu bench:", g["error"])
if "error" in c: print("cpu bench:", c["error"])
for tag in ("double", "float"):
    if f"{tag}_ms_per_step" in gc:
        print(f"compression scene ({gc.get('particles')} p, {gc.get('bonds')} b, 2 plates) gpu {tag}: "
              f"{gc[tag + '_ms_per_step']:.4f} ms/step, {gc[tag + '_achieved_GBps']:.0f} GB/s")
print("precision study:", json.dumps(pr, indent=None)[:1500])
print("goal: <= 0.10 ms per step on one H100")
PY
grep -E "^(prime|200 steps|float|pulled)" "$OUT/test_cuda_backend.log" 2>/dev/null
# at most 8 files come back from the device: the logs travel as one archive
(cd "$OUT" && tar czf logs.tgz ./*.log ./*.err ./*.csv status.txt 2> /dev/null && rm -f ./*.log ./*.err ./*.csv)
echo "logs: $OUT ($(ls "$OUT" | tr '\n' ' '))"
