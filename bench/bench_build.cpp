// The structure generator (ct2bpm build, Sect. 2.2.2) end to end on the full default phantom:
// phantom -> Otsu binarization -> hull, packing, carving, bonding, trimming, normalization,
// external areas. Prints JSON: wall and CPU time per step, peak memory, counts and quality.
//   bench_build [--threads N] [--sample] [--mask mask.vdb] [--seed N] [--contraction-rate R]
// CPU seconds are reported next to wall seconds: on a shared machine wall time measures the
// neighbours too, cpu_s / threads is what the run takes on idle cores.
#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <memory>
#include <utility>

#include "bench/bench_common.h"
#include "common/cpu_time.h"
#include "imaging/binarize.h"
#include "imaging/phantom.h"
#include "imaging/vdb_io.h"
#include "structure/pipeline.h"

using namespace pbpm;

int main(int argc, char** argv) {
  CLI::App app{"bench_build: the structure generator on the default phantom"};
  int threads = 0;
  bool sample = false;
  std::string mask;
  BuildParams p;
  app.add_option("--threads", threads, "worker threads (0 = all)");
  app.add_flag("--sample", sample, "the small phantom sample instead of the full pellet");
  app.add_option("--mask", mask, "a solid mask (.vdb) instead of the phantom");
  app.add_option("--seed", p.seed, "packing seed");
  app.add_option("--contraction-rate", p.packing.contractionRate, "FBA contraction rate");
  CLI11_PARSE(app, argc, argv);
  std::unique_ptr<tbb::global_control> gc;
  if (threads > 0) gc = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);

  bench::Json j;
  j.machine();
  j.num("threads", threads > 0 ? threads : double(std::thread::hardware_concurrency()));
  const double t0 = bench::now(), c0 = pbpm::cpuSeconds();
  BitMask solid;
  if (!mask.empty()) {
    solid = readMaskVdb(mask, "solid");
    j.str("input", mask);
  } else {
    const PhantomParams pp = sample ? PhantomParams::sample() : PhantomParams{};
    Phantom ph = makePhantom(pp);
    const AnyVolume grey(std::move(ph.grey));  // not a second copy of the grey volume
    solid = binarize(grey, otsuThreshold(grey), "phantom");
    j.str("input", sample ? "phantom sample" : "default phantom");
  }
  j.num("input.seconds", bench::now() - t0);
  j.num("input.cpu_s", pbpm::cpuSeconds() - c0);
  j.num("input.dims_x", solid.geom.dims[0]);
  j.num("input.dims_y", solid.geom.dims[1]);
  j.num("input.dims_z", solid.geom.dims[2]);
  j.num("input.voxel_size_m", solid.geom.voxel_size);

  bench::resetPeak();
  const double t1 = bench::now(), c1 = pbpm::cpuSeconds();
  BuildReport rep;
  const Structure s = buildStructure(solid, p, &rep);
  j.num("build.seconds", bench::now() - t1);
  j.num("build.cpu_s", pbpm::cpuSeconds() - c1);
  j.num("build.peak_rss_mb", bench::peakSinceResetMB());
  for (const auto& st : rep.steps) {
    j.num("step." + st.name + "_s", st.seconds);
    j.num("step." + st.name + "_cpu_s", st.cpuSeconds);
  }
  j.num("particles", double(s.particleCount()));
  j.num("bonds", double(s.bondCount()));
  j.num("bond_ratio_found", rep.bondRatioFound);
  j.num("bond_ratio", rep.bondRatio);
  j.num("packing.iterations", rep.packing.iterations);
  j.num("packing.porosity", rep.packing.porosity);
  j.num("packing.mean_overlap_r", rep.packing.meanOverlap);
  j.num("packing.max_overlap_r", rep.packing.maxOverlap);
  j.num("packing.max_wall_overlap_r", rep.packing.maxWallOverlap);
  j.num("carving.deleted", double(rep.carvedParticles));
  j.num("trimming.reduced", double(rep.bondsReduced));
  j.num("trimming.deleted", double(rep.bondsDeleted));
  for (int a = 0; a < 3; ++a) {
    const char* ax = a == 0 ? "x" : a == 1 ? "y" : "z";
    j.num(std::string("flux_before.") + ax, rep.normalize.fluxBefore[a]);
    j.num(std::string("flux_after.") + ax, rep.normalize.fluxAfter[a]);
  }
  j.num("porosity.ct", rep.ctPorosity);
  j.num("porosity.structure", rep.structurePorosity);
  j.num("external_area_m2", rep.externalArea);
  j.num("total.seconds", bench::now() - t0);
  j.num("total.cpu_s", pbpm::cpuSeconds() - c0);
  j.num("total.peak_rss_mb", bench::peakRssMB());
  j.print();
  return 0;
}
