// ct2bpm: microCT volume (or the built-in pellet phantom) -> OpenVDB mask -> external surface
// (and, with the structure library, the bonded-particle structure).
#include "apps/common/app_main.h"
#include "apps/ct2bpm/commands.h"

namespace pbpm::app {
GlobalOptions gGlobal;
}

int main(int argc, char** argv) {
  using namespace pbpm;
  CLI::App app{"ct2bpm: microCT volume or pellet phantom -> OpenVDB mask -> surface / bonded-particle structure"};
  app.option_defaults()->always_capture_default();  // --help shows every default
  app.require_subcommand(1);
  app.add_flag("-q,--quiet", app::gGlobal.quiet, "no progress output");
  app.add_option("--threads", app::gGlobal.threads, "worker threads (0 = all cores)")->check(CLI::NonNegativeNumber);
  app::addForceFlag(app);
  std::vector<std::pair<CLI::App*, app::Runner>> cmds;
  auto* ph = app.add_subcommand("phantom", "write the built-in pellet phantom (grey-value CT volume)");
  cmds.emplace_back(ph, app::addPhantomCommand(*ph));
  auto* mk = app.add_subcommand("mask", "binarize a CT volume into a solid mask (.vdb)");
  cmds.emplace_back(mk, app::addMaskCommand(*mk));
  auto* sf = app.add_subcommand("surface", "external surface reachable by bed material (Sect. 2.5.2)");
  cmds.emplace_back(sf, app::addSurfaceCommand(*sf));
  auto* bd = app.add_subcommand("build", "bonded-particle structure of Sect. 2.2.2 (structure.h5 + .xdmf)");
  cmds.emplace_back(bd, app::addBuildCommand(*bd));
  auto* cd = app.add_subcommand("conductivity", "effective conductivity of a structure's bond network per axis "
                                                "(Laplace solve); --out: conductance-normalized bond radii");
  cmds.emplace_back(cd, app::addConductivityCommand(*cd));
  int rc = kExitOk;
  if (!app::parseCommandLine(app, argc, argv, rc)) return rc;
  app::applyForce();
  const auto threads = app::limitThreads(app::gGlobal.threads);
  return app::runProgram("ct2bpm", [&] {
    for (auto& [sub, run] : cmds)
      if (sub->parsed()) run();
    return kExitOk;
  });
}
