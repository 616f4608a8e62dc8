// Transport-pass cost (solver/conversion/transport.h) on a large bonded block, thermal only (no
// mechanics): chemistry (drying + devolatilization) and shrinkage on, bed 1173 K, external area on
// the block's boundary (the lattice face area, spacing^2 per exposed face), dt = 0.5 x
// transportLimit (initial and fully converted state). The block: block_scene.h's lattice (R = 130 um,
// spacing 2.2 R, jitter 2 %, R_b = 50 um, bonds up to `--bond-reach` spacings); side 67:
// 300,763 particles / ~2.6 M bonds (reach 1.5; 1.75 adds the corner bonds: ~3.9 M).
// Runs `--time` simulated seconds (60) on the CPU (TransportPass, `--threads` TBB threads) and, when
// built with CUDA and a device exists, on the GPU (makeCudaTransport), from identical initial
// states; prints one JSON object: sizes, steps, dt, wall seconds per backend, ns per bond-step,
// the card's name, and max |T_cpu - T_gpu| (and how many particles differ at all) at the end.
//   bench_transport [--side 67] [--bond-reach 1.5] [--time 60] [--threads 0 (all)] [--max-steps N]
//                   [--no-cpu] [--no-gpu] [--no-shrinkage]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include "bench_common.h"
#include "common/cpu_time.h"
#include "solver/conversion/transport.h"
#include "solver/scene_builder.h"

#ifdef PBPM_BENCH_CUDA
#include <cuda_runtime.h>

#include "solver/cuda/cuda_backend.h"
#include "solver/cuda/transport.h"
#endif

namespace {

struct Options {
  int side = 67;
  double bondReach = 1.5;
  double simulatedTime = 60;
  int threads = 0;
  double dtFraction = 0.9;
  long maxSteps = 0;
  bool cpu = true, gpu = true, shrinkage = true;
};

pbpm::Scene thermalBlock(const Options& o) {
  pbpm::Scene s;
  s.particleMaterials = {pbpm::ParticleMaterial{"pellet", 1200.0, 160e6, 0.3}};
  pbpm::BlockSpec b;
  b.nx = b.ny = b.nz = o.side;
  b.radius = 130e-6;
  b.spacing = 2.2 * b.radius;
  b.jitter = 0.02 * b.spacing;
  b.bondReach = o.bondReach;
  b.bondRadius = 50e-6;
  pbpm::addBondedBlock(s, b);
  const int n = o.side;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int exposed = (i == 0) + (i == n - 1) + (j == 0) + (j == n - 1) + (k == 0) + (k == n - 1);
        s.particles[(std::size_t(k) * n + j) * n + i].externalArea = exposed * b.spacing * b.spacing;
      }
  pbpm::ThermalSettings& t = s.thermal;
  t.mechanics = false;
  t.thermal = true;
  t.chemistry = true;
  t.shrinkage = o.shrinkage;
  t.shrink.enabled = o.shrinkage;
  t.initialTemperature = 300;
  t.laws.external.bedTemperature = 1173;
  return s;
}

struct RunResult {
  double setup = 0, wall = 0, cpuSeconds = 0, minLimit = 1e300;
  std::uint64_t syncs = 0;
};

RunResult run(pbpm::TransportState& st, const pbpm::Scene& scene, double dt, long steps, bool gpu) {
  RunResult r;
  const double t0 = pbpm::bench::now();
  std::unique_ptr<pbpm::TransportStepper> pass;
#ifdef PBPM_BENCH_CUDA
  if (gpu) pass = pbpm::makeCudaTransport(st, scene);
#endif
  if (!pass) pass = pbpm::makeCpuTransport(st, scene);
  r.setup = pbpm::bench::now() - t0;
  const double t1 = pbpm::bench::now(), c1 = pbpm::cpuSeconds();
  for (long s = 0; s < steps; ++s) r.minLimit = std::min(r.minLimit, pass->step(dt));
  r.wall = pbpm::bench::now() - t1;
  r.cpuSeconds = pbpm::cpuSeconds() - c1;
  pass->syncToHost();
#ifdef PBPM_BENCH_CUDA
  if (gpu) r.syncs = pbpm::cudaTransportSyncs(*pass);
#endif
  return r;
}

void report(pbpm::bench::Json& j, const std::string& tag, const RunResult& r, long steps, std::size_t bonds,
            const pbpm::TransportState& st) {
  const pbpm::TransportTotals tot = pbpm::transportTotals(st);
  j.num(tag + "_setup_s", r.setup);
  j.num(tag + "_wall_s", r.wall);
  j.num(tag + "_cpu_s", r.cpuSeconds);
  j.num(tag + "_ms_per_step", 1e3 * r.wall / double(steps));
  j.num(tag + "_ns_per_bond_step", 1e9 * r.wall / double(steps) / double(bonds));
  j.num(tag + "_min_step_limit_s", r.minLimit);
  j.num(tag + "_mean_T_K", tot.meanTemperature);
  j.num(tag + "_max_T_K", tot.maxTemperature);
  j.num(tag + "_mass_ratio", tot.mass / tot.mass0);
  j.num(tag + "_heat_in_J", st.heatIn);
  j.num(tag + "_energy_residual_rel", (st.heatIn - st.sensible - st.latent - st.reaction) / st.heatIn);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("Transport-pass benchmark of the PelletBPM solver (thermal only, CPU and CUDA)");
  Options o;
  bool noCpu = false, noGpu = false, noShrinkage = false;
  app.add_option("--side", o.side, "particles per block edge (67: 300,763 particles)")->check(CLI::PositiveNumber);
  app.add_option("--bond-reach", o.bondReach, "bonds between particles closer than this many spacings (1.5: face + edge)");
  app.add_option("--time", o.simulatedTime, "simulated seconds")->check(CLI::PositiveNumber);
  app.add_option("--threads", o.threads, "TBB threads of the CPU run (0: all)")->check(CLI::NonNegativeNumber);
  app.add_option("--dt-fraction", o.dtFraction, "transport step / stability limit (0.9: the scenes' default)")
      ->check(CLI::Range(1e-3, 1.0));
  app.add_option("--max-steps", o.maxSteps, "stop after this many steps (0: --time decides)")->check(CLI::NonNegativeNumber);
  app.add_flag("--no-cpu", noCpu, "skip the CPU run");
  app.add_flag("--no-gpu", noGpu, "skip the CUDA run");
  app.add_flag("--no-shrinkage", noShrinkage, "shrinkage off (chemistry stays on)");
  CLI11_PARSE(app, argc, argv);
  o.cpu = !noCpu, o.gpu = !noGpu, o.shrinkage = !noShrinkage;
  if (o.threads <= 0) o.threads = tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, o.threads);
  try {
    pbpm::bench::Json j;
    j.str("benchmark", "bench_transport");
    const double t0 = pbpm::bench::now();
    const pbpm::Scene scene = thermalBlock(o);
    const pbpm::TransportState st0 = pbpm::makeTransportState(scene);
    const pbpm::TransportLimit lim = pbpm::transportLimit(st0, scene);
    const double build = pbpm::bench::now() - t0;
    const double dt = o.dtFraction * lim.dt;
    long steps = static_cast<long>(std::ceil(o.simulatedTime / dt - 1e-9));
    if (o.maxSteps > 0) steps = std::min(steps, o.maxSteps);
    std::fprintf(stderr, "bench_transport: %zu particles, %zu bonds, %s; dt %.4g s, %ld steps\n", st0.size(),
                 st0.bonds(), lim.describe().c_str(), dt, steps);
    j.num("particles", double(st0.size()));
    j.num("bonds", double(st0.bonds()));
    j.num("bonds_per_particle", double(st0.bonds()) / double(st0.size()));
    j.num("chemistry", 1);
    j.num("shrinkage", o.shrinkage ? 1 : 0);
    j.num("bed_temperature_K", scene.thermal.laws.external.bedTemperature);
    j.num("transport_limit_s", lim.dt);
    j.num("dt_s", dt);
    j.num("steps", double(steps));
    j.num("simulated_s", dt * double(steps));
    j.num("scene_build_s", build);
    j.num("threads", o.threads);

    pbpm::TransportState cpuState = st0, gpuState = st0;
    bool haveCpu = false, haveGpu = false;
    double cpuWall = 0, gpuWall = 0;
    if (o.cpu) {
      std::fprintf(stderr, "bench_transport: CPU run (%d threads)\n", o.threads);
      const RunResult r = run(cpuState, scene, dt, steps, false);
      report(j, "cpu", r, steps, st0.bonds(), cpuState);
      cpuWall = r.wall;
      haveCpu = true;
    }
#ifdef PBPM_BENCH_CUDA
    if (o.gpu && pbpm::cudaAvailable()) {
      cudaDeviceProp prop{};
      if (cudaGetDeviceProperties(&prop, 0) == cudaSuccess) j.str("device", prop.name);
      std::fprintf(stderr, "bench_transport: CUDA run (%s)\n", prop.name);
      const RunResult r = run(gpuState, scene, dt, steps, true);
      report(j, "gpu", r, steps, st0.bonds(), gpuState);
      j.num("gpu_host_syncs_per_step", double(r.syncs) / double(steps));
      gpuWall = r.wall;
      haveGpu = true;
    } else {
      j.str("device", o.gpu ? "none (no CUDA device)" : "skipped");
    }
#else
    j.str("device", "none (built without CUDA)");
#endif
    if (haveCpu && haveGpu) {
      double maxDiff = 0;
      std::size_t differ = 0;
      for (std::size_t k = 0; k < st0.size(); ++k) {
        const double d = std::fabs(cpuState.temperature[k] - gpuState.temperature[k]);
        maxDiff = std::max(maxDiff, d);
        differ += cpuState.temperature[k] != gpuState.temperature[k];
      }
      j.num("max_abs_T_cpu_minus_gpu_K", maxDiff);
      j.num("particles_T_differ", double(differ));
      j.num("gpu_speedup_vs_cpu", cpuWall / gpuWall);
      j.num("heat_in_rel_diff", std::fabs(cpuState.heatIn - gpuState.heatIn) / std::fabs(cpuState.heatIn));
    }
    j.num("peak_rss_MB", pbpm::bench::peakRssMB());
    j.machine();
    j.print();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_transport: %s\n", e.what());
    std::printf("{\"benchmark\": \"bench_transport\", \"error\": \"exception (see stderr)\"}\n");
    return 1;
  }
  return 0;
}
