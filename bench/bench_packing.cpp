// The force-biased packing (Sect. 2.2.2, structure/packing.cpp) alone, repeated, on a solid mask's
// hull: the hot spot of ct2bpm build at the paper's sizes. Prints JSON: per repetition the wall
// and CPU seconds, iterations, and a checksum of the packed positions (equal checksums = the same
// packing bit for bit, to check that a speed change kept the results).
//   ct2bpm mask --cylinder 3mm,15mm --out cyl.vdb
//   bench_packing --mask cyl.vdb --radius 80e-6 [--max-iterations N] [--reps R] [--threads T]
#include <CLI/CLI.hpp>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <cstring>

#include "bench/bench_common.h"
#include "common/cpu_time.h"
#include "imaging/vdb_io.h"
#include "structure/hull.h"
#include "structure/packing.h"

using namespace pbpm;

int main(int argc, char** argv) {
  CLI::App app{"bench_packing: the force-biased packing of ct2bpm build, alone"};
  std::string mask;
  int threads = 0, reps = 1;
  std::uint64_t seed = 1;
  PackingParams p;
  HullParams hp;
  app.add_option("--mask", mask, "solid mask (.vdb), e.g. from ct2bpm mask --cylinder 3mm,15mm")->required();
  app.add_option("--radius", p.radius, "particle radius (m)");
  app.add_option("--max-iterations", p.maxIterations, "FBA iteration limit");
  app.add_option("--reps", reps, "repetitions");
  app.add_option("--seed", seed, "packing seed");
  app.add_option("--threads", threads, "worker threads (0 = all)");
  CLI11_PARSE(app, argc, argv);
  if (threads <= 0) threads = tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);

  bench::Json j;
  j.machine();
  j.num("threads", threads);
  j.str("input", mask);
  j.num("radius_m", p.radius);
  const BitMask solid = readMaskVdb(mask, "solid");
  double t0 = bench::now();
  const Hull hull = Hull::make(solid, hp);
  j.num("hull.seconds", bench::now() - t0);
  j.str("hull", hull.describe());
  for (int r = 0; r < reps; ++r) {
    t0 = bench::now();
    const double c0 = cpuSeconds();
    const PackingResult res = packSpheres(hull, p, seed);
    const std::string k = "rep" + std::to_string(r) + ".";
    j.num(k + "seconds", bench::now() - t0);
    j.num(k + "cpu_s", cpuSeconds() - c0);
    j.num(k + "iterations", res.iterations);
    j.num(k + "particles", double(res.count));
    j.num(k + "mean_overlap_r", res.meanOverlap);
    std::uint64_t h = 1469598103934665603ull;  // FNV-1a over the positions' bytes
    for (double v : res.position) {
      std::uint64_t b;
      std::memcpy(&b, &v, 8);
      for (int q = 0; q < 8; ++q) h = (h ^ ((b >> (8 * q)) & 0xff)) * 1099511628211ull;
    }
    char hex[20];
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
    j.str(k + "checksum", hex);
  }
  j.print();
}
