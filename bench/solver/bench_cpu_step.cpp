// CPU step cost on the benchmark blocks of block_scene.h (side 51: 132,651 particles / 1,155,150
// bonds; --plates --side 52 --bond-fraction 0.9: the compression scene). dt = 6e-7 s (the paper's)
// unless the critical estimate is lower (then the estimate is used and reported). Times `steps`
// steps after a warm-up of 5 and prints JSON.
//   bench_cpu_step [--side 51] [--steps 50] [--threads 0 (all)] [--no-contacts] [--plates]
//                  [--bond-fraction F] [--float | --mixed] [--dt S (forced, even above the estimate)]
//                  [--spacing-ratio 2.2] [--export scene.txt (for bench/compare)]
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include "bench_common.h"
#include "common/cpu_time.h"
#include "block_scene.h"
#include "solver/scene_builder.h"
#include "solver/simulation.h"

namespace {

template <class T>
void run(const pbpm::Scene& scene, int steps, int threads, bool contacts) {
  const double t0 = pbpm::bench::now();
  pbpm::Simulation<T> sim(scene);
  const double setup = pbpm::bench::now() - t0;
  const double critical = sim.timestepEstimate().critical;
  const double dt = scene.timestep.dt;
  sim.run(5);
  const double t1 = pbpm::bench::now(), c1 = pbpm::cpuSeconds();
  std::uint64_t builds = 0;
  sim.run(steps, [&](const pbpm::Simulation<T>& x) {
    builds += x.lastStep().neighboursRebuilt;
    return true;
  });
  const double elapsed = pbpm::bench::now() - t1, cpu = pbpm::cpuSeconds() - c1;

  pbpm::bench::Json j;
  j.str("benchmark", "bench_cpu_step");
  j.str("precision", scene.mixedPrecision ? "mixed" : sizeof(T) == 8 ? "double" : "float");
  j.num("particles", double(scene.particles.size()));
  j.num("bonds", double(scene.bonds.size()));
  j.num("contact_pairs_listed", double(sim.state().contacts.size()));
  j.num("neighbour_builds_timed", double(builds));
  j.num("contacts_enabled", contacts ? 1 : 0);
  j.num("walls", double(scene.walls.size()));
  j.num("threads", threads);
  j.num("steps", steps);
  j.num("dt_s", dt);
  j.num("critical_dt_s", critical);
  j.str("critical_dt", sim.timestepEstimate().describe());
  j.num("dt_stable_by_estimate", dt <= critical ? 1 : 0);
  j.num("setup_s", setup);
  j.num("ms_per_step", 1e3 * elapsed / steps);
  j.num("ns_per_bond_step", 1e9 * elapsed / steps / double(scene.bonds.size()));
  // CPU time of all threads: on a shared machine the wall time includes waiting for a core.
  j.num("cpu_ms_per_step", 1e3 * cpu / steps);
  j.num("cpu_ns_per_bond_step", 1e9 * cpu / steps / double(scene.bonds.size()));
  j.num("broken_bonds", double(sim.breakEvents().size()));
  j.num("kinetic_energy_J", sim.lastStep().kineticEnergy);
  j.num("peak_rss_MB", pbpm::bench::peakRssMB());
  j.machine();
  j.print();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("CPU step benchmark of the PelletBPM solver");
  int steps = 50, threads = 0;
  pbpm::bench::BlockBench blk;
  bool noContacts = false, useFloat = false, useMixed = false;
  double forcedDt = 0;
  app.add_option("--side", blk.side, "particles per block edge (51: 132651 particles)");
  app.add_option("--steps", steps, "timed steps");
  app.add_option("--threads", threads, "TBB threads (0: all)");
  app.add_flag("--no-contacts", noContacts, "switch off particle-particle contact detection");
  app.add_flag("--plates", blk.plates, "two plates, the top one moving down (the compression scene)");
  app.add_option("--bond-fraction", blk.bondFraction, "share of the lattice bonds kept")->check(CLI::Range(0.0, 1.0));
  app.add_flag("--float", useFloat, "single precision backend");
  app.add_flag("--mixed", useMixed, "mixed precision (particles double, bonds float)")->excludes("--float");
  app.add_option("--dt", forcedDt, "time step in s, used even above the critical estimate");
  app.add_option("--spacing-ratio", blk.spacingRatio, "lattice spacing / R (2.2; below 2 neighbours overlap)");
  std::string exportPath;
  app.add_option("--export", exportPath,
                 "also write the scene as text (particles, bonds, materials, dt) for the peer-code comparison "
                 "(bench/compare)");
  CLI11_PARSE(app, argc, argv);
  if (threads <= 0) threads = tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);

  blk.contacts = !noContacts;
  pbpm::Scene scene = pbpm::bench::makeBenchBlock(blk);
  scene.timestep.dt = 6e-7;
  {
    // Use the paper's 6e-7 s only if the estimate allows it.
    pbpm::Scene probe = scene;
    probe.timestep.allowAboveCritical = true;
    pbpm::Simulation<double> est(probe);
    if (est.timestepEstimate().critical < scene.timestep.dt) scene.timestep.dt = est.timestepEstimate().critical;
    std::fprintf(stderr, "%s\n", est.timestepEstimate().describe().c_str());
  }
  if (forcedDt > 0) {
    scene.timestep.dt = forcedDt;
    scene.timestep.allowAboveCritical = true;
  }
  if (!exportPath.empty()) {
    std::FILE* f = std::fopen(exportPath.c_str(), "w");
    if (!f) {
      std::fprintf(stderr, "cannot write %s\n", exportPath.c_str());
      return 2;
    }
    const pbpm::ParticleMaterial& m = scene.particleMaterials[0];
    const pbpm::BondMaterial& bm = scene.bondMaterials[0];
    std::fprintf(f, "dt %.17g\nmaterial %.17g %.17g %.17g\nbond_material %.17g %.17g %.17g %.17g\n", scene.timestep.dt,
                 m.youngsModulus, m.poissonRatio, m.density, bm.youngsModulus, bm.poissonRatio, bm.normalStrength,
                 bm.shearStrength);
    std::fprintf(f, "particles %zu\n", scene.particles.size());
    for (const pbpm::ParticleSpec& q : scene.particles)
      std::fprintf(f, "%.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", q.position.x, q.position.y, q.position.z, q.radius,
                   q.velocity.x, q.velocity.y, q.velocity.z);
    std::fprintf(f, "bonds %zu\n", scene.bonds.size());
    for (const pbpm::BondSpec& b : scene.bonds) std::fprintf(f, "%u %u %.17g\n", b.i, b.j, b.radius);
    if (std::fclose(f) != 0) return 2;
  }
  scene.mixedPrecision = useMixed;
  try {
    if (useFloat) run<float>(scene, steps, threads, !noContacts);
    else run<double>(scene, steps, threads, !noContacts);
  } catch (const pbpm::SimulationError& e) {
    pbpm::bench::Json j;
    j.str("benchmark", "bench_cpu_step");
    j.num("dt_s", scene.timestep.dt);
    j.str("error", e.what());
    j.print();
    return 1;
  }
  return 0;
}
