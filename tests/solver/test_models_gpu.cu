// The per-interaction laws are single-source (PBPM_HD): this test runs them in a CUDA kernel and on
// the host on the same random inputs and compares. It is the first tier-2 test (CPU vs GPU) and
// checks that solver/models/ compiles for the device; the CUDA backend's kernels will call exactly
// these functions. Differences come only from floating-point contraction (FMA) on the device:
// tolerance 1e-11 relative in double, 2e-5 in float. Label `gpu`; skipped without a device.
#include <gtest/gtest.h>

#include <cuda_runtime.h>

#include <cmath>
#include <random>
#include <vector>

#include "solver/models/bond.h"
#include "solver/models/breakage.h"
#include "solver/models/hertz_mindlin.h"
#include "solver/models/integrate.h"
#include "solver/models/wall.h"

namespace pbpm {
namespace {

#define CUDA_OK(call)                                                                    \
  do {                                                                                   \
    const cudaError_t e = (call);                                                        \
    ASSERT_EQ(e, cudaSuccess) << #call << ": " << cudaGetErrorString(e);                 \
  } while (0)

template <class T>
struct Case {
  BondEnds<T> ends;
  BondHistory<T> history;
  Sphere<T> a, b;
  Vec3<T> shear;
  WallPlane<T> wall;
  Vec3<T> wallShear;
};

template <class T>
struct Result {
  BondLoad<T> bond;
  BondHistory<T> history;
  BondStress<T> stress;
  std::uint8_t broken;
  PairLoad<T> pair;
  Vec3<T> shear;
  WallLoad<T> wallLoad;
  Vec3<T> wallShear;
  Vec3<T> kicked;
};

template <class T>
PBPM_HD void evaluate(const BondParams<T>& bp, const ContactParams<T>& cp, const Case<T>& c, Result<T>& r) {
  const T dt = T(3e-7);
  r.history = c.history;
  r.bond = bondUpdate(bp, T(50e-6), T(280e-6), c.ends, dt, r.history);
  r.stress = bondStress(T(50e-6), r.bond.normalForce, r.history);
  r.broken = bondBreakage(bp, r.stress);
  r.shear = c.shear;
  r.pair = sphereContact(cp, c.a, c.b, dt, r.shear);
  r.wallShear = c.wallShear;
  r.wallLoad = wallContact(cp, c.wall, c.a, dt, r.wallShear);
  r.kicked = halfKick(c.a.v, r.pair.forceJ, T(1) / c.a.mass, T(0.5) * dt, DampingParams<T>{DampingKind::Local, T(0.3)}, false);
}

template <class T>
__global__ void evaluateKernel(BondParams<T> bp, ContactParams<T> cp, const Case<T>* cases, Result<T>* out, int n) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k < n) evaluate(bp, cp, cases[k], out[k]);
}

template <class T>
std::vector<Case<T>> randomCases(int n) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1, 1);
  const auto v3 = [&](double s) { return Vec3<T>{T(s * u(rng)), T(s * u(rng)), T(s * u(rng))}; };
  std::vector<Case<T>> cases(n);
  const T r = T(130e-6), m = T(1.1e-8), inertia = T(0.4) * m * r * r;
  for (Case<T>& c : cases) {
    c.ends = {v3(1e-6), Vec3<T>{T(280e-6), T(0), T(0)} + v3(20e-6), v3(0.1), v3(0.1), v3(1e3), v3(1e3)};
    c.history = {v3(1e-2), v3(1e-8), T(1e-8 * u(rng))};
    c.a = {v3(1e-6), v3(0.1), v3(1e3), r, m, inertia};
    c.b = {Vec3<T>{T(255e-6), T(0), T(0)} + v3(5e-6), v3(0.1), v3(1e3), r, m, inertia};
    c.shear = v3(1e-7);
    c.wall = {Vec3<T>{T(0), T(0), T(-125e-6)}, Vec3<T>{T(0), T(0), T(1)}, v3(0.05)};
    c.wallShear = v3(1e-7);
  }
  return cases;
}

template <class T>
double relDiff(const Vec3<T>& a, const Vec3<T>& b) {
  const double scale = std::max(norm(vec3Cast<double>(a)), 1e-300);
  return norm(vec3Cast<double>(a) - vec3Cast<double>(b)) / scale;
}

template <class T>
void compareDeviceWithHost(double tol) {
  int devices = 0;
  if (cudaGetDeviceCount(&devices) != cudaSuccess || devices == 0) GTEST_SKIP() << "no CUDA device";
  const int n = 4096;
  const std::vector<Case<T>> cases = randomCases<T>(n);
  const BondParams<T> bp{T(160e6), T(160e6 / 2.6), T(30e6), T(30e6)};
  const ContactParams<T> cp{T(87.9e6), T(36.2e6), T(0.39), T(0.5), T(0.05), false, true};
  std::vector<Result<T>> host(n), device(n);
  for (int k = 0; k < n; ++k) evaluate(bp, cp, cases[k], host[k]);

  Case<T>* dCases = nullptr;
  Result<T>* dOut = nullptr;
  CUDA_OK(cudaMalloc(&dCases, n * sizeof(Case<T>)));
  CUDA_OK(cudaMalloc(&dOut, n * sizeof(Result<T>)));
  CUDA_OK(cudaMemcpy(dCases, cases.data(), n * sizeof(Case<T>), cudaMemcpyHostToDevice));
  evaluateKernel<T><<<(n + 127) / 128, 128>>>(bp, cp, dCases, dOut, n);
  CUDA_OK(cudaGetLastError());
  CUDA_OK(cudaDeviceSynchronize());
  CUDA_OK(cudaMemcpy(device.data(), dOut, n * sizeof(Result<T>), cudaMemcpyDeviceToHost));
  CUDA_OK(cudaFree(dCases));
  CUDA_OK(cudaFree(dOut));

  double worst = 0;
  int contacts = 0, walls = 0;
  for (int k = 0; k < n; ++k) {
    const Result<T>&h = host[k], &d = device[k];
    worst = std::max({worst, relDiff(h.bond.forceJ, d.bond.forceJ), relDiff(h.bond.torqueI, d.bond.torqueI),
                      relDiff(h.bond.torqueJ, d.bond.torqueJ), relDiff(h.history.shearForce, d.history.shearForce),
                      relDiff(h.history.bendingMoment, d.history.bendingMoment), relDiff(h.kicked, d.kicked)});
    EXPECT_EQ(h.broken, d.broken);
    if (h.pair.normalForce != T(0)) {
      ++contacts;
      worst = std::max({worst, relDiff(h.pair.forceJ, d.pair.forceJ), relDiff(h.pair.torqueI, d.pair.torqueI),
                        relDiff(h.shear, d.shear)});
    }
    if (h.wallLoad.normalForce != T(0)) {
      ++walls;
      worst = std::max({worst, relDiff(h.wallLoad.force, d.wallLoad.force), relDiff(h.wallLoad.torque, d.wallLoad.torque)});
    }
  }
  std::printf("%s: worst relative difference device vs host %.3e (%d contacts, %d wall contacts of %d)\n",
              sizeof(T) == 8 ? "double" : "float", worst, contacts, walls, n);
  EXPECT_GT(contacts, n / 2);
  EXPECT_GT(walls, n / 4);
  EXPECT_LT(worst, tol);
}

// Without FMA contraction (the build's default, as for the solver's kernels) host and device do
// the same IEEE operations in the same order (sqrt and division are correctly rounded on both), so
// the results must be identical. With contraction (PELLETBPM_CUDA_FMA=ON) the differences measured on
// the H100 were 1.2e-11 (double) and 5.6e-4 (float, in quantities formed by cancellation); the
// bounds leave a factor of ~4 above them.
#ifdef PBPM_TEST_NO_FMA
TEST(ModelsGpu, DoubleMatchesHost) { compareDeviceWithHost<double>(1e-300); }
TEST(ModelsGpu, FloatMatchesHost) { compareDeviceWithHost<float>(1e-30f); }
#else
TEST(ModelsGpu, DoubleMatchesHost) { compareDeviceWithHost<double>(5e-11); }
TEST(ModelsGpu, FloatMatchesHost) { compareDeviceWithHost<float>(2e-3); }
#endif

}  // namespace
}  // namespace pbpm
