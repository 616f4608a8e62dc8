// ct2bpm conductivity: the effective conductivity of a structure's bond network per axis
// (structure/conductivity.h: a Laplace solve, each bond a conductor k A_b / L_b), independent of
// the voxel flux measure of Sect. 2.2.2 step 5; with --out, the conductance normalization (bond
// radii scaled until k_eff / k = 1 per axis) written as a new structure.
#include <cmath>

#include "apps/ct2bpm/commands.h"
#include "apps/ct2bpm/report.h"
#include "common/error.h"
#include "imaging/ct_io.h"
#include "structure/conductivity.h"
#include "structure/structure_io.h"

namespace pbpm::app {

Runner addConductivityCommand(CLI::App& app) {
  struct Opts {
    std::string structure, out, json, margin = "0.5mm";
    double tolerance = 0.01;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("--structure", o->structure, "structure.h5 to measure")->required();
  app.add_option("--margin", o->margin,
                 "the measuring box: the largest square prism inside the cylinder of the centres, this far from "
                 "its mantle and ends (default 0.5mm)");
  app.add_option("--out", o->out,
                 "write the structure with conductance-normalized bond radii (k_eff/k = 1 per axis) here");
  app.add_option("--tolerance", o->tolerance, "accepted |k_eff/k - 1| per axis with --out (default 0.01)")
      ->check(CLI::PositiveNumber);
  app.add_option("--json", o->json, "write the summary as JSON");
  return [o] {
    const double margin = parseLength(o->margin, "--margin");
    Structure s = readStructure(o->structure);
    if (!o->out.empty() && std::filesystem::weakly_canonical(o->out) == std::filesystem::weakly_canonical(o->structure))
      throw InputError("--out '" + o->out + "': expected a file other than --structure");
    const ConductivityBox box = innerBox(s, margin);
    const NetworkConductivity k = networkConductivity(s, box);
    Json j;
    j["command"] = "conductivity";
    j["structure"] = o->structure;
    j["box_lo_m"] = box.lo;
    j["box_hi_m"] = box.hi;
    for (int a = 0; a < 3; ++a) {
      const char* name[] = {"x", "y", "z"};
      j["k_eff_over_k"][name[a]] = k.axis[a].ratio;
      j["particles"][name[a]] = k.axis[a].particles;
      j["cg_iterations"][name[a]] = k.axis[a].iterations;
    }
    if (!o->out.empty()) {
      const ConductanceNormalization n = conductanceNormalize(s, box, o->tolerance);
      s.attributes["conductance_normalization"] = "k_eff/k per axis " + std::to_string(n.before[0]) + " " +
                                                  std::to_string(n.before[1]) + " " + std::to_string(n.before[2]) +
                                                  " -> " + std::to_string(n.after[0]) + " " +
                                                  std::to_string(n.after[1]) + " " + std::to_string(n.after[2]);
      writeStructure(s, o->out);
      j["normalized"] = {{"out", o->out}, {"after", n.after}, {"iterations", n.iterations}};
    }
    emitReport(j, o->json);
  };
}

}  // namespace pbpm::app
