// Traffic experiment of issue 12, measured before building it: can the bond loads be accumulated in
// L2-resident per-particle accumulators with deterministic 64-bit fixed-point atomics (integer
// addition is order-independent, so CPU = GPU bit for bit could survive) instead of today's per-bond
// record that the gather reads back through the particle -> bond CSR?
//
// On the benchmark block's bond pattern (side^3 lattice, face + edge neighbours, bonds sorted by
// (i, j): 132,651 particles / 1,155,150 bonds for side 51), the memory side of each design, with a
// synthetic float load per bond computed from its index (the law is left out: it is the same in
// every design):
//   records     each bond reads its pair and writes its 36-B float record (force on j, torques on
//               i and j): the store of today's bond kernel (mixed precision)
//   gather      each particle reads its CSR entries and, per entry, 24 B of the record; sums; writes
//               its force and torque: the loads of today's gather
//   atomics     each bond reads its pair and adds 6 fixed-point components (2^-40 units) to i's and
//               6 to j's accumulator: 12 red.global.add.u64 per bond
//   aggregated  the same, the i side first summed over the warp's lanes with the same i
//               (__match_any_sync; bonds sorted by i put ~9 consecutive bonds on one i)
//   drain       each particle reads its 6 accumulators, converts, writes force and torque, zeroes
//               them: the per-particle pass that replaces the gather's loads
// Prints JSON: median microseconds of 21 launches each, and the two designs' sums.
//   bench_atomics [--side 51]
#include <cuda_runtime.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

#define CHECK(call)                                                                                   \
  do {                                                                                                \
    const cudaError_t e_ = (call);                                                                    \
    if (e_ != cudaSuccess) throw std::runtime_error(std::string(#call) + ": " + cudaGetErrorString(e_)); \
  } while (0)

struct Pair {
  std::uint32_t i, j;
};

constexpr unsigned kThreads = 256;
constexpr float kScale = 1099511627776.0f;  // 2^40

__device__ inline float3 load(std::uint32_t k, float s) {
  const float a = float(k % 1013u) * 1e-3f - 0.5f;
  return make_float3(a * s, (a + 0.25f) * s, (0.125f - a) * s);
}

__global__ void recordsKernel(const Pair* pair, std::uint32_t nb, float3* rec) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= nb) return;
  const Pair q = pair[k];
  const float s = float((q.i ^ q.j) & 7u) + 1.0f;  // uses the pair, as the law would
  rec[3 * std::size_t(k)] = load(k, s);
  rec[3 * std::size_t(k) + 1] = load(k + 1, s);
  rec[3 * std::size_t(k) + 2] = load(k + 2, s);
}

__global__ void gatherKernel(const std::uint32_t* start, const std::uint32_t* entry, const float3* rec, std::uint32_t n,
                             float3* f, float3* t) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= n) return;
  float3 fs = make_float3(0, 0, 0), ts = make_float3(0, 0, 0);
  for (std::uint32_t e = start[k]; e < start[k + 1]; ++e) {
    const std::uint32_t x = entry[e];
    const float3 a = rec[3 * std::size_t(x >> 1)], b = rec[3 * std::size_t(x >> 1) + 1 + (x & 1u)];
    const float sg = (x & 1u) ? 1.0f : -1.0f;
    fs.x += sg * a.x, fs.y += sg * a.y, fs.z += sg * a.z;
    ts.x += b.x, ts.y += b.y, ts.z += b.z;
  }
  f[k] = fs;
  t[k] = ts;
}

__device__ inline unsigned long long fixed(float v) {
  return static_cast<unsigned long long>(__float2ll_rn(v * kScale));
}

__device__ inline void add6(unsigned long long* acc, std::uint32_t p, const unsigned long long v[6]) {
#pragma unroll
  for (int c = 0; c < 6; ++c) atomicAdd(acc + 6 * std::size_t(p) + c, v[c]);
}

template <bool kAggregate>
__global__ void atomicsKernel(const Pair* pair, std::uint32_t nb, unsigned long long* acc) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  const bool in = k < nb;
  const Pair q = in ? pair[k] : Pair{0xffffffffu, 0};
  const float s = float((q.i ^ q.j) & 7u) + 1.0f;
  const float3 f = load(k, s), ti = load(k + 1, s), tj = load(k + 2, s);
  unsigned long long vi[6] = {fixed(-f.x), fixed(-f.y), fixed(-f.z), fixed(ti.x), fixed(ti.y), fixed(ti.z)};
  const unsigned long long vj[6] = {fixed(f.x), fixed(f.y), fixed(f.z), fixed(tj.x), fixed(tj.y), fixed(tj.z)};
  if constexpr (kAggregate) {
    // Every lane of the warp is here (out-of-range lanes carry i = ~0 and add nothing).
    const unsigned peers = __match_any_sync(0xffffffffu, q.i);
    const unsigned lane = threadIdx.x & 31u;
    const unsigned leader = __ffs(peers) - 1;
#pragma unroll
    for (int c = 0; c < 6; ++c) {
      unsigned long long sum = 0;
      for (unsigned m = peers; m; m &= m - 1) sum += __shfl_sync(peers, vi[c], __ffs(m) - 1);
      vi[c] = sum;
    }
    if (in && lane == leader) add6(acc, q.i, vi);
  } else {
    if (in) add6(acc, q.i, vi);
  }
  if (in) add6(acc, q.j, vj);
}

__global__ void drainKernel(unsigned long long* acc, std::uint32_t n, float3* f, float3* t) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= n) return;
  float v[6];
#pragma unroll
  for (int c = 0; c < 6; ++c) {
    v[c] = float(static_cast<long long>(acc[6 * std::size_t(k) + c])) / kScale;
    acc[6 * std::size_t(k) + c] = 0;
  }
  f[k] = make_float3(v[0], v[1], v[2]);
  t[k] = make_float3(v[3], v[4], v[5]);
}

template <class Launch>
double medianMicros(Launch launch) {
  cudaEvent_t a, b;
  CHECK(cudaEventCreate(&a));
  CHECK(cudaEventCreate(&b));
  launch();  // warm-up
  std::vector<double> t;
  for (int r = 0; r < 21; ++r) {
    CHECK(cudaEventRecord(a));
    launch();
    CHECK(cudaEventRecord(b));
    CHECK(cudaEventSynchronize(b));
    float ms = 0;
    CHECK(cudaEventElapsedTime(&ms, a, b));
    t.push_back(1e3 * ms);
  }
  CHECK(cudaGetLastError());
  CHECK(cudaEventDestroy(a));
  CHECK(cudaEventDestroy(b));
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int side = 51;
  for (int a = 1; a + 1 < argc; ++a)
    if (!std::strcmp(argv[a], "--side")) side = std::atoi(argv[a + 1]);
  try {
    int devices = 0;
    if (cudaGetDeviceCount(&devices) != cudaSuccess || devices == 0) {
      std::printf("{\"benchmark\": \"bench_atomics\", \"error\": \"no CUDA device\"}\n");
      return 2;
    }
    // The lattice's bonds, sorted by (i, j): each particle to its positive face and edge neighbours.
    const int s = side;
    const auto id = [s](int x, int y, int z) { return std::uint32_t((z * s + y) * s + x); };
    const int off[9][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}, {1, -1, 0}, {1, 0, 1}, {1, 0, -1}, {0, 1, 1}, {0, 1, -1}};
    std::vector<Pair> pairs;
    for (int z = 0; z < s; ++z)
      for (int y = 0; y < s; ++y)
        for (int x = 0; x < s; ++x)
          for (const auto& o : off) {
            const int X = x + o[0], Y = y + o[1], Z = z + o[2];
            if (X < 0 || Y < 0 || Z < 0 || X >= s || Y >= s || Z >= s) continue;
            const std::uint32_t i = id(x, y, z), j = id(X, Y, Z);
            pairs.push_back({std::min(i, j), std::max(i, j)});
          }
    std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.i != b.i ? a.i < b.i : a.j < b.j; });
    const std::uint32_t n = std::uint32_t(s) * s * s, nb = std::uint32_t(pairs.size());
    std::vector<std::uint32_t> start(n + 1, 0), entry(2 * std::size_t(nb));
    for (const Pair& q : pairs) ++start[q.i + 1], ++start[q.j + 1];
    for (std::uint32_t k = 0; k < n; ++k) start[k + 1] += start[k];
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::uint32_t b = 0; b < nb; ++b) {
      entry[fill[pairs[b].i]++] = 2 * b;
      entry[fill[pairs[b].j]++] = 2 * b + 1;
    }
    Pair* dPair;
    std::uint32_t *dStart, *dEntry;
    float3 *dRec, *dF, *dT;
    unsigned long long* dAcc;
    CHECK(cudaMalloc(&dPair, sizeof(Pair) * nb));
    CHECK(cudaMalloc(&dStart, sizeof(std::uint32_t) * (n + 1)));
    CHECK(cudaMalloc(&dEntry, sizeof(std::uint32_t) * entry.size()));
    CHECK(cudaMalloc(&dRec, sizeof(float3) * 3 * std::size_t(nb)));
    CHECK(cudaMalloc(&dF, sizeof(float3) * n));
    CHECK(cudaMalloc(&dT, sizeof(float3) * n));
    CHECK(cudaMalloc(&dAcc, sizeof(unsigned long long) * 6 * std::size_t(n)));
    CHECK(cudaMemcpy(dPair, pairs.data(), sizeof(Pair) * nb, cudaMemcpyHostToDevice));
    CHECK(cudaMemcpy(dStart, start.data(), sizeof(std::uint32_t) * (n + 1), cudaMemcpyHostToDevice));
    CHECK(cudaMemcpy(dEntry, entry.data(), sizeof(std::uint32_t) * entry.size(), cudaMemcpyHostToDevice));
    CHECK(cudaMemset(dAcc, 0, sizeof(unsigned long long) * 6 * std::size_t(n)));
    const unsigned gb = (nb + kThreads - 1) / kThreads, gp = (n + kThreads - 1) / kThreads;
    const double records = medianMicros([&] { recordsKernel<<<gb, kThreads>>>(dPair, nb, dRec); });
    const double gather = medianMicros([&] { gatherKernel<<<gp, kThreads>>>(dStart, dEntry, dRec, n, dF, dT); });
    const double atomics = medianMicros([&] { atomicsKernel<false><<<gb, kThreads>>>(dPair, nb, dAcc); });
    const double aggregated = medianMicros([&] { atomicsKernel<true><<<gb, kThreads>>>(dPair, nb, dAcc); });
    const double drain = medianMicros([&] { drainKernel<<<gp, kThreads>>>(dAcc, n, dF, dT); });
    // Both designs must give the same loads (to the fixed point's resolution): one more of each, compared.
    recordsKernel<<<gb, kThreads>>>(dPair, nb, dRec);
    gatherKernel<<<gp, kThreads>>>(dStart, dEntry, dRec, n, dF, dT);
    std::vector<float3> f1(n), f2(n);
    CHECK(cudaMemcpy(f1.data(), dF, sizeof(float3) * n, cudaMemcpyDeviceToHost));
    CHECK(cudaMemset(dAcc, 0, sizeof(unsigned long long) * 6 * std::size_t(n)));
    atomicsKernel<true><<<gb, kThreads>>>(dPair, nb, dAcc);
    drainKernel<<<gp, kThreads>>>(dAcc, n, dF, dT);
    CHECK(cudaMemcpy(f2.data(), dF, sizeof(float3) * n, cudaMemcpyDeviceToHost));
    double maxDiff = 0, maxF = 0;
    for (std::uint32_t k = 0; k < n; ++k) {
      maxDiff = std::max({maxDiff, double(std::fabs(f1[k].x - f2[k].x)), double(std::fabs(f1[k].y - f2[k].y))});
      maxF = std::max(maxF, double(std::fabs(f1[k].x)));
    }
    cudaDeviceProp prop{};
    CHECK(cudaGetDeviceProperties(&prop, 0));
    std::printf("{\"benchmark\": \"bench_atomics\", \"device\": \"%s\", \"particles\": %u, \"bonds\": %u,\n"
                " \"records_us\": %.2f, \"gather_us\": %.2f, \"atomics_us\": %.2f, \"aggregated_us\": %.2f, \"drain_us\": %.2f,\n"
                " \"records_plus_gather_us\": %.2f, \"atomics_plus_drain_us\": %.2f, \"aggregated_plus_drain_us\": %.2f,\n"
                " \"atomics_per_step\": %.0f, \"designs_max_force_difference\": %.3g, \"max_force\": %.3g}\n",
                prop.name, n, nb, records, gather, atomics, aggregated, drain, records + gather, atomics + drain,
                aggregated + drain, 12.0 * nb, maxDiff, maxF);
    cudaFree(dPair), cudaFree(dStart), cudaFree(dEntry), cudaFree(dRec), cudaFree(dF), cudaFree(dT), cudaFree(dAcc);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_atomics: %s\n", e.what());
    return 1;
  }
  return 0;
}
