// Generates the full default pellet phantom (550 x 550 x 1100 voxels of 12 um) and prints one
// JSON object: size, wall time, peak memory, truth porosity and the solved gap fraction.
// Usage: bench_phantom [--threads N] [--seed S] [--quiet]
#include <sys/resource.h>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <CLI/CLI.hpp>
#include <memory>

#include "bench/bench_common.h"
#include "common/cpu_time.h"
#include "common/progress.h"
#include "imaging/phantom.h"

int main(int argc, char** argv) {
  CLI::App app{"bench_phantom: time the default pellet phantom"};
  int threads = 0;
  std::uint64_t seed = 1;
  bool quiet = false;
  app.add_option("--threads", threads, "TBB threads (0: all cores)");
  app.add_option("--seed", seed, "phantom seed");
  app.add_flag("--quiet", quiet, "no progress on stderr");
  CLI11_PARSE(app, argc, argv);
  std::unique_ptr<tbb::global_control> gc;
  if (threads > 0) gc = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);

  pbpm::PhantomParams p;
  p.seed = seed;
  pbpm::Progress progress("phantom", quiet);
  const double rss0 = pbpm::bench::peakRssMB(), t0 = pbpm::bench::now(), c0 = pbpm::cpuSeconds();
  const pbpm::Phantom ph = pbpm::makePhantom(p, &progress);
  const double t1 = pbpm::bench::now(), c1 = pbpm::cpuSeconds();
  progress.done();

  pbpm::bench::Json j;
  j.str("benchmark", "phantom");
  j.num("dims.x", p.dims[0]), j.num("dims.y", p.dims[1]), j.num("dims.z", p.dims[2]);
  j.num("voxel_size_m", p.voxelSize);
  j.num("seed", double(seed));
  j.num("threads", threads > 0 ? threads : double(tbb::info::default_concurrency()));
  j.num("time_s", t1 - t0);
  j.num("cpu_s", c1 - c0);
  j.num("mvoxels_per_s", double(ph.grey.geom.count()) / (t1 - t0) / 1e6);
  j.num("peak_rss_mb", pbpm::bench::peakRssMB());
  j.num("peak_rss_before_mb", rss0);
  j.num("output_mb", double(ph.grey.data.size() * 2 + ph.truth.words.size() * 8) / 1048576.0);
  j.num("porosity_truth", ph.porosity);
  j.num("porosity_target", p.targetPorosity);
  j.num("gap_fraction_used", ph.gapFraction);
  j.num("pellet_voxels", double(ph.pelletVoxels));
  j.machine();
  j.print();
  return 0;
}
