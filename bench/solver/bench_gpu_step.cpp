// GPU step cost on the benchmark blocks of solver/block_scene.h (the same scenes as bench_cpu_step;
// side 51: 132651 particles / 1155150 bonds; --plates --side 52 --bond-fraction 0.9: the
// compression scene). dt as in bench_cpu_step (the paper's 6e-7 s unless the critical estimate is
// lower). For each precision: prime, 20 warm-up
// steps, then `repeats` timings of `steps` steps with cudaEvents (each step ends with the backend's
// stream synchronised, so the events bracket complete steps); the median is reported. Bandwidth:
// cudaStepBytes() (traffic_model.h: the compulsory traffic model of docs/solver-gpu.md) over the
// time per step, next to a device-to-device cudaMemcpy of 1 GB (counted as read + write) as the
// ceiling.
//   bench_gpu_step [--side 51] [--steps 200] [--repeats 7] [--no-contacts] [--plates] [--bond-fraction F]
//                  [--precision all|both|double|mixed|float]  (all: double, mixed, float)
#include <cuda_runtime.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "bench_common.h"
#include "block_scene.h"
#include "traffic_model.h"
#include "solver/cuda/cuda_backend.h"
#include "solver/simulation.h"

namespace {

#define CHECK(call)                                                                                           \
  do {                                                                                                        \
    const cudaError_t e_ = (call);                                                                            \
    if (e_ != cudaSuccess)                                                                                    \
      throw std::runtime_error(std::string(#call) + " at " + __FILE__ + ":" + std::to_string(__LINE__) + ": " + \
                               cudaGetErrorString(e_));                                                       \
  } while (0)

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Device-to-device copy of a 1 GB buffer: GB/s counting read + write (2 bytes moved per byte).
double memcpyBandwidth() {
  const std::size_t bytes = std::size_t(1) << 30;
  void *a = nullptr, *b = nullptr;
  CHECK(cudaMalloc(&a, bytes));
  CHECK(cudaMalloc(&b, bytes));
  CHECK(cudaMemset(a, 1, bytes));
  CHECK(cudaMemcpy(b, a, bytes, cudaMemcpyDeviceToDevice));
  cudaEvent_t e0, e1;
  CHECK(cudaEventCreate(&e0));
  CHECK(cudaEventCreate(&e1));
  std::vector<double> t;
  for (int r = 0; r < 10; ++r) {
    CHECK(cudaEventRecord(e0));
    CHECK(cudaMemcpyAsync(b, a, bytes, cudaMemcpyDeviceToDevice));
    CHECK(cudaEventRecord(e1));
    CHECK(cudaEventSynchronize(e1));
    float ms = 0;
    CHECK(cudaEventElapsedTime(&ms, e0, e1));
    t.push_back(ms * 1e-3);
  }
  CHECK(cudaEventDestroy(e0));
  CHECK(cudaEventDestroy(e1));
  CHECK(cudaFree(a));
  CHECK(cudaFree(b));
  return 2.0 * double(bytes) / median(t) / 1e9;
}

template <class T>
void run(pbpm::Scene scene, int steps, int repeats, bool contacts, double ceiling, pbpm::bench::Json& j,
         const std::string& tag) {
  scene.mixedPrecision = tag == "mixed";
  pbpm::State<T> state = pbpm::makeState<T>(scene);
  const double t0 = pbpm::bench::now();
  std::unique_ptr<pbpm::Backend<T>> backend = pbpm::makeCudaBackend<T>(state, scene);
  pbpm::StepStats stats;
  backend->prime(stats);
  const double setup = pbpm::bench::now() - t0;
  for (int s = 0; s < 20; ++s) backend->step(stats);
  cudaEvent_t e0, e1;
  CHECK(cudaEventCreate(&e0));
  CHECK(cudaEventCreate(&e1));
  std::vector<double> perStep;
  std::size_t rebuilds = 0, broken = 0;
  const std::uint64_t syncs0 = pbpm::cudaBackendInfo(*backend).hostSyncs;
  for (int r = 0; r < repeats; ++r) {
    CHECK(cudaEventRecord(e0));
    for (int s = 0; s < steps; ++s) {
      backend->step(stats);
      rebuilds += stats.neighboursRebuilt;
      broken += stats.broken.size();
    }
    CHECK(cudaEventRecord(e1));
    CHECK(cudaEventSynchronize(e1));
    float ms = 0;
    CHECK(cudaEventElapsedTime(&ms, e0, e1));
    perStep.push_back(double(ms) / steps);
  }
  CHECK(cudaEventDestroy(e0));
  CHECK(cudaEventDestroy(e1));
  const pbpm::CudaBackendInfo info = pbpm::cudaBackendInfo(*backend);
  const double ms = median(perStep);
  const std::size_t nb = scene.bonds.size();
  const double bytes = pbpm::bench::cudaStepBytes(scene.particles.size(), nb, 2 * nb, info.pairs, scene.walls.size(),
                                                  sizeof(T), scene.mixedPrecision ? sizeof(float) : sizeof(T),
                                                  contacts, contacts);
  const double gbs = bytes / (ms * 1e-3) / 1e9;
  j.num(tag + "_setup_s", setup);
  j.num(tag + "_ms_per_step", ms);
  j.num(tag + "_ms_per_step_min", *std::min_element(perStep.begin(), perStep.end()));
  j.num(tag + "_ms_per_step_max", *std::max_element(perStep.begin(), perStep.end()));
  j.num(tag + "_ns_per_bond_step", 1e6 * ms / double(nb));
  j.num(tag + "_bytes_per_step", bytes);
  j.num(tag + "_achieved_GBps", gbs);
  j.num(tag + "_fraction_of_memcpy", gbs / ceiling);
  j.num(tag + "_host_syncs_per_step", double(info.hostSyncs - syncs0) / (double(steps) * repeats));
  j.num(tag + "_contact_pairs_listed", info.pairs);
  j.num(tag + "_neighbour_rebuilds_timed", double(rebuilds));
  j.num(tag + "_broken_bonds_timed", double(broken));
  j.num(tag + "_kinetic_energy_J", stats.kineticEnergy);
  j.num(tag + "_meets_0.10ms_goal", ms <= 0.10 ? 1 : 0);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("GPU step benchmark of the PelletBPM solver");
  int steps = 200, repeats = 7;
  bool noContacts = false;
  pbpm::bench::BlockBench blk;
  std::string precision = "all";
  app.add_option("--side", blk.side, "particles per block edge (51: 132651 particles)");
  app.add_option("--steps", steps, "steps per timed repeat");
  app.add_option("--repeats", repeats, "timed repeats (the median is reported)");
  app.add_flag("--no-contacts", noContacts, "switch off particle-particle contact detection");
  app.add_flag("--plates", blk.plates, "two plates, the top one moving down (the compression scene)");
  app.add_option("--bond-fraction", blk.bondFraction, "share of the lattice bonds kept")->check(CLI::Range(0.0, 1.0));
  app.add_option("--precision", precision, "all (double, mixed, float), both (double, float), double, mixed or float")
      ->check(CLI::IsMember({"all", "both", "double", "mixed", "float"}));
  CLI11_PARSE(app, argc, argv);
  try {
    if (!pbpm::cudaAvailable()) {
      std::printf("{\"benchmark\": \"bench_gpu_step\", \"error\": \"no CUDA device\"}\n");
      return 2;
    }
    blk.contacts = !noContacts;
    pbpm::Scene scene = pbpm::bench::makeBenchBlock(blk);
    scene.timestep.dt = 6e-7;
    {
      pbpm::Scene probe = scene;
      probe.timestep.allowAboveCritical = true;
      pbpm::State<double> st = pbpm::makeState<double>(probe);
      const pbpm::TimestepEstimate est = pbpm::estimateTimestep(st, pbpm::makeModelTables<double>(probe), probe);
      if (est.critical < scene.timestep.dt) scene.timestep.dt = est.critical;
      std::fprintf(stderr, "%s\n", est.describe().c_str());
    }
    scene.timestep.allowAboveCritical = true;  // dt is the estimate itself when it is below 6e-7
    cudaDeviceProp prop{};
    CHECK(cudaGetDeviceProperties(&prop, 0));
    const double ceiling = memcpyBandwidth();
    pbpm::bench::Json j;
    j.str("benchmark", "bench_gpu_step");
    j.str("device", prop.name);
    j.num("particles", double(scene.particles.size()));
    j.num("bonds", double(scene.bonds.size()));
    j.num("contacts_enabled", noContacts ? 0 : 1);
    j.num("walls", double(scene.walls.size()));
    j.num("dt_s", scene.timestep.dt);
    j.num("steps_per_repeat", steps);
    j.num("repeats", repeats);
    j.num("memcpy_d2d_GBps", ceiling);
    j.str("memcpy_d2d_note", "1 GB device-to-device cudaMemcpy, read + write counted");
    const auto wanted = [&](const char* p) {
      return precision == p || precision == "all" || (precision == "both" && std::string(p) != "mixed");
    };
    if (wanted("double")) run<double>(scene, steps, repeats, !noContacts, ceiling, j, "double");
    if (wanted("mixed")) run<double>(scene, steps, repeats, !noContacts, ceiling, j, "mixed");
    if (wanted("float")) run<float>(scene, steps, repeats, !noContacts, ceiling, j, "float");
    j.machine();
    j.print();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_gpu_step: %s\n", e.what());
    std::printf("{\"benchmark\": \"bench_gpu_step\", \"error\": \"exception (see stderr)\"}\n");
    return 1;
  }
  return 0;
}
