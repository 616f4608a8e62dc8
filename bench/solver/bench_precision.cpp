// Speed against error of the solver's precisions on the compression scene of block_scene.h (a
// bonded block between two plates, the top one moving down): the same scene is advanced for
// `steps` steps with every backend and precision built in, and each result is compared with the
// CPU double run. For scale, the time-discretization error is measured too: CPU double at dt/2
// (2 x steps) against CPU double at dt. A precision is good enough when its error is well below
// that discretization error.
// Error measures at the end (all relative):
//   dx_max_R   max |x - x_ref| / R over particles
//   dx_rms_R   rms |x - x_ref| / R
//   wall_force |F_top - F_top,ref| / |F_top,ref|
//   kinetic    |E_k - E_k,ref| / E_k,ref
//   broken     broken bonds (count), next to the reference's
//   bench_precision [--side 21] [--steps 2000] [--plate-speed 0.2] [--threads 0]
#include <cstdio>
#include <functional>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include "bench_common.h"
#include "block_scene.h"
#include "solver/cpu/cpu_backend.h"
#include "solver/simulation.h"
#include "solver/timestep_estimate.h"
#ifdef PBPM_BENCH_CUDA
#include "solver/cuda/cuda_backend.h"
#endif

namespace {

using namespace pbpm;

struct Outcome {
  std::vector<Vec3d> x;
  Vec3d topForce{};
  double kinetic = 0;
  std::size_t broken = 0;
  double msPerStep = 0;
  std::string backend;
};

template <class T>
using Factory = std::function<std::unique_ptr<Backend<T>>(State<T>&, const Scene&)>;

template <class T>
Outcome advance(const Scene& scene, int steps, const Factory<T>& make) {
  State<T> state = makeState<T>(scene);
  std::unique_ptr<Backend<T>> b = make(state, scene);
  StepStats st;
  b->prime(st);
  Outcome o;
  o.backend = b->name();
  o.broken = st.broken.size();
  const double t0 = bench::now();
  for (int s = 0; s < steps; ++s) {
    b->step(st);
    o.broken += st.broken.size();
  }
  b->syncToHost();
  o.msPerStep = 1e3 * (bench::now() - t0) / steps;
  o.kinetic = st.kineticEnergy;
  o.topForce = st.wallForce[1];
  o.x.resize(state.particles.position.size());
  for (std::size_t i = 0; i < o.x.size(); ++i) {
    const auto& p = state.particles.position[i];
    o.x[i] = {double(p.x), double(p.y), double(p.z)};
  }
  return o;
}

void compare(bench::Json& j, const std::string& tag, const Outcome& o, const Outcome& ref, double r) {
  double mx = 0, sum = 0;
  for (std::size_t i = 0; i < o.x.size(); ++i) {
    const double d = norm(o.x[i] - ref.x[i]);
    mx = std::max(mx, d);
    sum += d * d;
  }
  j.str(tag + ".backend", o.backend);
  j.num(tag + ".ms_per_step", o.msPerStep);
  j.num(tag + ".dx_max_R", mx / r);
  j.num(tag + ".dx_rms_R", std::sqrt(sum / double(o.x.size())) / r);
  j.num(tag + ".wall_force", norm(o.topForce - ref.topForce) / norm(ref.topForce));
  j.num(tag + ".kinetic", std::abs(o.kinetic - ref.kinetic) / ref.kinetic);
  j.num(tag + ".broken", double(o.broken));
}

template <class T>
Factory<T> cpuFactory() {
  return [](State<T>& s, const Scene& sc) -> std::unique_ptr<Backend<T>> {
    return std::make_unique<CpuBackend<T>>(s, makeModelTables<T>(sc), sc);
  };
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("Speed against error of the solver's precisions (compression scene)");
  int steps = 2000, threads = 0;
  bench::BlockBench blk;
  blk.side = 21;
  blk.plates = true;
  blk.plateSpeed = 0.2;
  app.add_option("--side", blk.side, "particles per block edge");
  app.add_option("--steps", steps, "steps at dt");
  app.add_option("--plate-speed", blk.plateSpeed, "speed of the top plate, m/s");
  app.add_option("--threads", threads, "TBB threads (0: all)");
  CLI11_PARSE(app, argc, argv);
  if (threads <= 0) threads = tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);

  Scene scene = bench::makeBenchBlock(blk);
  {
    Scene probe = scene;
    probe.timestep.allowAboveCritical = true;
    State<double> st = makeState<double>(probe);
    const TimestepEstimate est = estimateTimestep(st, makeModelTables<double>(probe), probe);
    scene.timestep.dt = std::min(6e-7, est.critical);
    std::fprintf(stderr, "%s\n", est.describe().c_str());
  }
  scene.timestep.allowAboveCritical = true;  // dt is at most the estimate
  const double r = scene.particles[0].radius;

  bench::Json j;
  j.str("benchmark", "bench_precision");
  j.str("scene", "bonded block between two plates (block_scene.h), top plate moving down");
  j.num("particles", double(scene.particles.size()));
  j.num("bonds", double(scene.bonds.size()));
  j.num("dt_s", scene.timestep.dt);
  j.num("steps", steps);
  j.num("plate_speed_mps", blk.plateSpeed);
  j.num("threads", threads);
  try {
    const Outcome ref = advance<double>(scene, steps, cpuFactory<double>());
    j.num("reference.ms_per_step", ref.msPerStep);
    j.num("reference.top_force_N", norm(ref.topForce));
    j.num("reference.kinetic_J", ref.kinetic);
    j.num("reference.broken", double(ref.broken));
    Scene half = scene;
    half.timestep.dt = 0.5 * scene.timestep.dt;
    compare(j, "cpu_double_half_dt", advance<double>(half, 2 * steps, cpuFactory<double>()), ref, r);
    compare(j, "cpu_float", advance<float>(scene, steps, cpuFactory<float>()), ref, r);
#ifdef PBPM_BENCH_CUDA
    if (cudaAvailable()) {
      j.str("device", cudaDeviceName());
      const Factory<double> gd = [](State<double>& s, const Scene& sc) { return makeCudaBackend<double>(s, sc); };
      const Factory<float> gf = [](State<float>& s, const Scene& sc) { return makeCudaBackend<float>(s, sc); };
      compare(j, "gpu_double", advance<double>(scene, steps, gd), ref, r);
      compare(j, "gpu_float", advance<float>(scene, steps, gf), ref, r);
    } else {
      j.str("device", "none (no CUDA device)");
    }
#else
    j.str("device", "none (built without CUDA)");
#endif
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_precision: %s\n", e.what());
    j.str("error", e.what());
    j.print();
    return 1;
  }
  j.machine();
  j.print();
  return 0;
}
