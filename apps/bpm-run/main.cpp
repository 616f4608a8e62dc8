// bpm-run: scene.toml (+ structure.h5) -> bonded-particle run -> results.h5 + .xdmf + history.csv.
// Thin: parses arguments, picks the backend, calls pbpm::runScene (solver/io/run.h), prints the
// summary. Exit codes (DESIGN.md): 0 done (also when interrupted with a checkpoint written),
// 2 bad input or usage, 1 internal failure (including a run that blew up).

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <string>

#include "apps/common/app_main.h"
#include "common/error.h"
#include "solver/io/run.h"

#ifdef PBPM_HAVE_CUDA_BACKEND
#include "solver/cuda/cuda_backend.h"
#include "solver/cuda/transport.h"
#endif
#ifdef PBPM_HAVE_IMAGING_AREAS
#include "coupling/imaging_area_provider.h"
#endif

namespace {

#ifdef PBPM_HAVE_CUDA_BACKEND
// One factory per real type: RunOptions::backend (double) and backendFloat (float).
template <class T>
std::unique_ptr<pbpm::Backend<T>> cudaFactory(pbpm::State<T>& state, const pbpm::ModelTables<T>&,
                                              const pbpm::Scene& scene) {
  return pbpm::makeCudaBackend<T>(state, scene);
}

// RunOptions::transport: the CUDA transport pass (scenes with heat transfer / conversion).
std::unique_ptr<pbpm::TransportStepper> cudaTransportFactory(pbpm::TransportState& state, const pbpm::Scene& scene) {
  return pbpm::makeCudaTransport(state, scene);
}
#endif

}  // namespace

int main(int argc, char** argv) {
  using namespace pbpm;
  CLI::App app{"bpm-run: run a bonded-particle scene (scene.toml, docs/scene.md) and write results.h5 "
               "(docs/results.md)"};
  app.option_defaults()->always_capture_default();  // --help shows every default
  RunOptions opt;
  std::string backend = "cpu";
  int threads = 0;
  app.add_option("--scene", opt.scene, "scene file (TOML); optional with --restart (the stored scene is used)");
  app.add_option("--structure", opt.structure, "structure.h5 (ct2bpm build): particles and bonds");
  app.add_option("--out", opt.out, "results file (.h5); <stem>.xdmf and <stem>.history.csv go next to it")->required();
  app.add_option("--backend", backend, "cpu or cuda")->check(CLI::IsMember({"cpu", "cuda"}));
  app.add_option("--threads", threads, "worker threads (0 = all cores)")->check(CLI::NonNegativeNumber);
  app.add_option("--restart", opt.restart, "continue from the checkpoint of this results file");
  app.add_option("--precision", opt.precision,
                 "real type of the solver: double (default), mixed (particles and their integration in double, "
                 "bond state, law and loads in float) or float; outputs are float64 either way; with "
                 "--restart the checkpoint's (another one is refused)")
      ->check(CLI::IsMember({"double", "mixed", "float"}));
  app.add_flag("-q,--quiet", opt.quiet, "no progress output");
  app::addForceFlag(app);
  int rc = kExitOk;
  if (!app::parseCommandLine(app, argc, argv, rc)) return rc;
  app::applyForce();
  const auto limit = app::limitThreads(threads);
  return app::runProgram("bpm-run", [&] {
#ifdef PBPM_HAVE_IMAGING_AREAS
    opt.areaProvider = &makeImagingAreaProvider;
#endif
    if (backend == "cuda") {
#ifdef PBPM_HAVE_CUDA_BACKEND
      if (!cudaAvailable())
        throw InputError("--backend cuda: no usable CUDA device on this machine (driver or GPU missing)");
      opt.backend = &cudaFactory<double>;
      opt.backendFloat = &cudaFactory<float>;
      opt.transport = &cudaTransportFactory;
      opt.backendName = "cuda";
#else
      throw InputError("--backend cuda: this build has no CUDA backend (nvcc was not found when it was configured); "
                       "use --backend cpu");
#endif
    }
    try {
      const RunSummary s = runScene(opt);
      std::fputs(s.summaryText().c_str(), stdout);
      if (s.stopReason == "interrupted")
        std::fprintf(stderr, "bpm-run: interrupted; %s holds a checkpoint: continue with --restart %s\n",
                     opt.out.c_str(), opt.out.c_str());
    } catch (const SimulationError& e) {
      std::fprintf(stderr, "bpm-run: simulation failed: %s\n", e.what());
      return kExitInternal;
    }
    return kExitOk;
  });
}
