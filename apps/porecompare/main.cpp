// porecompare: voxelizes a simulated state (structure.h5 or a results snapshot; Eqs. 6-11 at the
// CT's voxel size and frame) and compares its porosity and pores with the CT (Sect. 3.3, Figs. 6
// and 8): global and open porosity inside the pellet hull, with the particles' internal porosity,
// Dice of the pore masks, radial and axial profiles, and pore-size distributions by local thickness.
// Writes DIR/metrics.json (docs/porecompare.md lists every key).
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <tuple>
#include <vector>

#include "analysis/compression.h"
#include "analysis/distance.h"
#include "analysis/fragments.h"
#include "analysis/model_state.h"
#include "analysis/porosity.h"
#include "analysis/report.h"
#include "apps/common/app_main.h"
#include "apps/ct2bpm/commands.h"
#include "apps/ct2bpm/report.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "common/sha256.h"
#include "imaging/ct_io.h"
#include "imaging/morphology.h"
#include "imaging/voxelize.h"
#include "structure/hull.h"

namespace pbpm::app {
GlobalOptions gGlobal;
}

namespace {

using namespace pbpm;
using app::Json;

double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

Json profileJson(const Profile& p) {
  Json j;
  j["centre_m"] = p.centre;
  std::vector<Json> v;
  for (const double x : p.porosity) v.push_back(std::isfinite(x) ? Json(x) : Json(nullptr));
  j["porosity"] = v;
  j["hull_voxels"] = p.hullVoxels;
  return j;
}

Json sizesJson(const PoreSizes& s) {
  Json j;
  j["voxels"] = s.voxels;
  j["mean_m"] = s.mean;
  j["d10_m"] = s.d10;
  j["d50_m"] = s.d50;
  j["median_m"] = s.d50;
  j["d90_m"] = s.d90;
  j["bin_edges_m"] = s.binEdges;
  j["volume_fraction"] = s.volumeFraction;
  return j;
}

// Pores inside the hull: hull & ~solid.
BitMask poresIn(const BitMask& solid, const BitMask& hull) {
  BitMask p = hull;
  andNotInPlace(p, solid);
  return p;
}

// One slice as RGB: `plane` 0 = x-z at y = index (z horizontal), 1 = x-y at z = index. Model colours
// particle / bond / pore (inside the hull) / outside; CT colours solid / pore / outside.
struct SliceImage {
  std::vector<std::uint8_t> rgb;
  int w = 0, h = 0;
};
SliceImage slice(const GridGeometry& g, int plane, int index, int step, const BitMask& hull, const BitMask* particle,
                 const BitMask* bond, const BitMask* solid) {
  SliceImage s;
  const int U = plane == 0 ? g.dims[2] : g.dims[0], V = plane == 0 ? g.dims[0] : g.dims[1];
  s.w = (U + step - 1) / step, s.h = (V + step - 1) / step;
  s.rgb.assign(std::size_t(s.w) * s.h * 3, 255);
  for (int v = 0; v < s.h; ++v)
    for (int u = 0; u < s.w; ++u) {
      const int a = u * step, b = v * step;
      const int x = plane == 0 ? b : a, y = plane == 0 ? index : b, z = plane == 0 ? a : index;
      std::uint8_t c[3] = {255, 255, 255};
      const bool in = hull.get(x, y, z);
      if (solid) {
        if (solid->get(x, y, z)) c[0] = c[1] = c[2] = 150;
        else if (in) c[0] = 30, c[1] = 60, c[2] = 140;
      } else if (particle->get(x, y, z)) {
        c[0] = 230, c[1] = 140, c[2] = 40;
      } else if (bond->get(x, y, z)) {
        c[0] = 60, c[1] = 160, c[2] = 70;
      } else if (in) {
        c[0] = 30, c[1] = 60, c[2] = 140;
      }
      std::copy(c, c + 3, &s.rgb[(std::size_t(v) * s.w + u) * 3]);
    }
  return s;
}

std::vector<double> scaled(const std::vector<double>& v, double f) {
  std::vector<double> o(v);
  for (double& x : o) x *= f;
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"porecompare: voxelize a simulated pellet and compare its porosity and pores with the CT"};
  cli.option_defaults()->always_capture_default();  // --help shows every default
  app::MaskSource src;
  src.addOptions(cli, true);
  std::string structure, results, snapshot = "last", out, hullClosing = "500um", probe = "100um", modelHull = "own";
  int radialBins = 30, axialBins = 60;
  std::string rawDiameter;
  cli.add_option("--structure", structure, "structure.h5 (ct2bpm build): the raw state");
  cli.add_option("--results", results, "results.h5 (bpm-run): a snapshot of the simulated state");
  cli.add_option("--snapshot", snapshot, "with --results: 'last' or the snapshot number (default last)");
  cli.add_option("--out", out, "output folder (metrics.json)")->required();
  cli.add_option("--hull-closing", hullClosing,
                 "ball diameter that closes the pellet hull, as ct2bpm build's hull.closing_diameter (default 500um)");
  cli.add_option("--model-hull", modelHull,
                 "the pellet volume the model's porosity is counted in: 'own' (the model closed like the CT: a "
                 "shrunk or broken pellet in its own hull) or 'ct' (the CT's hull, as ct2bpm build counts)")
      ->check(CLI::IsMember({"own", "ct"}));
  cli.add_option("--probe", probe, "bed-material probe of the open porosity, Sect. 2.5.2 (default 100um)");
  cli.add_option("--raw-diameter", rawDiameter,
                 "compression runs: the raw pellet diameter that strain is measured against (default: the CT hull's "
                 "extent along x, the platens' axis)");
  cli.add_option("--radial-bins", radialBins, "radial profile bins (default 30)")->check(CLI::Range(1, 100000));
  cli.add_option("--axial-bins", axialBins, "axial profile bins (default 60)")->check(CLI::Range(1, 100000));
  bool printJson = false;
  cli.add_flag("-q,--quiet", app::gGlobal.quiet, "no progress output, no JSON on stdout (unless --json)");
  cli.add_flag("--json", printJson, "print metrics.json on stdout, also with -q");
  cli.add_option("--threads", app::gGlobal.threads, "worker threads (0 = all cores)")->check(CLI::NonNegativeNumber);
  app::addForceFlag(cli);
  int rc = kExitOk;
  if (!app::parseCommandLine(cli, argc, argv, rc)) return rc;
  app::applyForce();
  const auto threads = app::limitThreads(app::gGlobal.threads);
  return app::runProgram("porecompare", [&] {
    const auto t0 = std::chrono::steady_clock::now();
    if (structure.empty() == results.empty())
      throw InputError("give exactly one of --structure (a ct2bpm structure) and --results (a bpm-run results file)");
    const double hullD = parseLength(hullClosing, "--hull-closing"), probeD = parseLength(probe, "--probe");
    if (!(hullD > 0) || !(probeD > 0)) throw InputError("--hull-closing and --probe: expected positive lengths");
    const std::filesystem::path dir(out);
    if (std::filesystem::exists(dir) && !std::filesystem::is_directory(dir))
      throw InputError("--out '" + out + "': exists and is not a folder");
    OutputFolder folder(dir);  // removed again if the run fails before writing into it
    // Every output is written aside and all are committed together at the end: a failure (a full
    // disk while writing the report) leaves none of them.
    std::vector<std::unique_ptr<AtomicOutput>> staged;
    const auto stage = [&](const std::filesystem::path& path, const std::string& text) {
      staged.push_back(std::make_unique<AtomicOutput>(path));
      staged.back()->write(text);
    };
    for (const char* f : {"metrics.json", "report.html", "force_displacement.csv"})
      requireWritableParent(dir / f, "--out");

    // The CT side.
    app::MaskSource::Result ct = src.load();
    const GridGeometry& g = ct.solid.geom;
    const std::string modelFile = structure.empty() ? results : structure;
    const ModelState m = structure.empty() ? readResultsState(results, snapshot) : readStructureState(structure);
    if (m.voxelSize > 0 && std::fabs(m.voxelSize / g.voxel_size - 1) > 1e-6)
      throw InputError(modelFile + ": voxel_size " + std::to_string(m.voxelSize) + " m differs from the CT's " +
                       std::to_string(g.voxel_size) + " m; expected the CT the structure was built from (or --voxel-size)");
    // The model voxelized on the CT's grid (intact bonds only).
    std::vector<std::int64_t> pair;
    std::vector<double> bondRadius;
    for (std::size_t b = 0; b < m.intact.size(); ++b)
      if (m.intact[b]) pair.push_back(m.pair[2 * b]), pair.push_back(m.pair[2 * b + 1]), bondRadius.push_back(m.bondRadius[b]);
    const ParticlesView pv{m.position.data(), m.radius.data(), m.radius.size()};
    const BondsView bv{pair.data(), bondRadius.data(), bondRadius.size()};
    const Voxelization v = voxelize(g, pv, bv, nullptr);
    BitMask model = v.particle;
    orInPlace(model, v.bond);
    const double tVox = since(t0);

    auto tk = std::chrono::steady_clock::now();
    HullParams hp;
    hp.closingDiameter = hullD;
    validate(hp);
    const BitMask hull = Hull::make(ct.solid, hp, nullptr).mask(g, nullptr);
    std::size_t overlap = 0;
    for (std::size_t w = 0; w < hull.words.size(); ++w) overlap += std::popcount(hull.words[w] & model.words[w]);
    if (!overlap)
      throw InputError(modelFile + ": its voxelized particles do not overlap the CT's pellet hull; expected the same "
                       "frame (the structure built from this CT)");
    // The model's own pellet volume (default): its solid closed exactly as the CT's. Dice is taken
    // where both hulls are (the voxels inside both pellets).
    const BitMask modelHullMask = modelHull == "own" ? Hull::make(model, hp, nullptr).mask(g, nullptr) : hull;
    BitMask bothHulls = hull;
    andInPlace(bothHulls, modelHullMask);
    const double tHull = since(tk);
    tk = std::chrono::steady_clock::now();
    const BitMask probeCt = closedObject(ct.solid, probeD), probeModel = closedObject(model, probeD);
    const double tProbe = since(tk);
    const PorosityResult pc = porosity(ct.solid, hull, probeCt, radialBins, axialBins);
    const PorosityResult pm = porosity(model, modelHullMask, probeModel, radialBins, axialBins);
    // Particles' internal porosity (Eq. 33) as pore volume: phi_i times the particle's sphere volume
    // for the particles whose centre lies in the hull.
    const double h = g.voxel_size, h3 = h * h * h;
    double internal = 0;
    for (std::size_t k = 0; k < m.radius.size(); ++k) {
      const int i = int(std::lround((m.position[3 * k] - g.origin[0]) / h)),
                j = int(std::lround((m.position[3 * k + 1] - g.origin[1]) / h)),
                l = int(std::lround((m.position[3 * k + 2] - g.origin[2]) / h));
      if (i < 0 || j < 0 || l < 0 || i >= g.dims[0] || j >= g.dims[1] || l >= g.dims[2] || !modelHullMask.get(i, j, l))
        continue;
      internal += m.porosity[k] * 4.0 / 3.0 * M_PI * m.radius[k] * m.radius[k] * m.radius[k] / h3;
    }
    const BitMask poreCt = poresIn(ct.solid, hull), poreModel = poresIn(model, modelHullMask);
    const double d = dice(poreCt, poreModel, bothHulls);
    const double tPorosity = since(t0) - tVox;
    const PoreSizes sc = poreSizesOf(poreCt), sm = poreSizesOf(poreModel);
    const double tSizes = since(t0) - tVox - tPorosity;

    Json j;
    j["program"] = "porecompare";
    j["ct"] = ct.source;
    j["ct_sha256"] = src.ct.empty() ? std::string() : (std::filesystem::is_regular_file(src.ct) ? sha256File(src.ct) : std::string());
    j["model"] = modelFile;
    j["model_sha256"] = sha256File(modelFile);
    j["snapshot"] = m.snapshot;
    j["snapshot_time_s"] = m.time;
    j["voxel_size_m"] = h;
    j["dims"] = g.dims;
    j["hull_closing_m"] = hullD;
    j["probe_m"] = probeD;
    j["hull_voxels"] = pc.hullVoxels;
    j["model_hull"] = modelHull;
    j["model_hull_voxels"] = pm.hullVoxels;
    j["dice_voxels"] = bothHulls.countOn();
    j["porosity_ct"] = pc.porosity;
    j["porosity_model"] = pm.porosity;
    j["porosity_model_with_particle_porosity"] =
        std::min(1.0, (double(pm.poreVoxels) + internal) / double(pm.hullVoxels));
    j["open_porosity_ct"] = pc.openPorosity;
    j["open_porosity_model"] = pm.openPorosity;
    j["dice_pores"] = d;
    j["pore_sizes_ct"] = sizesJson(sc);
    j["pore_sizes_model"] = sizesJson(sm);
    j["radial_profile_ct"] = profileJson(pc.radial);
    j["radial_profile_model"] = profileJson(pm.radial);
    j["axial_profile_ct"] = profileJson(pc.axial);
    j["axial_profile_model"] = profileJson(pm.axial);
    j["axis_xy_m"] = {pc.axisX, pc.axisY};
    j["seconds"] = {{"load_and_voxelize", tVox}, {"porosity", tPorosity}, {"hull_closing", tHull}, {"probe_closings", tProbe}, {"pore_sizes", tSizes}, {"total", since(t0)}};
    // Fragments of the chosen state (analysis/fragments.h): components of the intact-bond graph.
    struct Pair {
      std::uint32_t i, j;
    };
    std::vector<Pair> pairs(m.intact.size());
    for (std::size_t b = 0; b < pairs.size(); ++b)
      pairs[b] = {static_cast<std::uint32_t>(m.pair[2 * b]), static_cast<std::uint32_t>(m.pair[2 * b + 1])};
    const Fragments fr = findFragments(
        m.radius.size(), pairs, [&](std::size_t b) { return m.intact[b] != 0; }, [](std::size_t) { return true; },
        m.mass.empty() ? nullptr : m.mass.data());
    std::map<std::uint32_t, std::uint32_t> bySize;  // particles per fragment -> fragments
    for (const std::uint32_t n : fr.size) ++bySize[n];
    Json fj;
    fj["count"] = fr.count();
    fj["single_particles"] = fr.singles();
    fj["largest_fraction"] = fr.largestFraction();
    fj["largest_fraction_by"] = m.mass.empty() ? "particles" : "mass";
    std::vector<Json> hist;
    for (const auto& [n, c] : bySize) hist.push_back(Json{{"particles", n}, {"fragments", c}});
    fj["size_distribution"] = hist;
    j["fragments"] = fj;
    // A compression run (two platens, docs/compression.md): force against strain and its numbers.
    std::optional<CompressionCurve> comp;
    if (!results.empty()) {
      std::vector<std::string> names = {"wall0_displacement", "wall1_displacement", "broken_bonds",
                                        "contact_particle_fraction", "broken_bonds_per_contact_particle",
                                        "broken_bonds_per_other_particle"};
      for (const char* w : {"wall0", "wall1"})
        for (const char* a : {"_force_x", "_force_y", "_force_z"}) names.push_back(std::string(w) + a);
      const auto hv = readHistory(results, names);
      std::map<std::string, std::vector<double>> H(hv.begin(), hv.end());
      if (H.count("wall1_displacement") && !H["wall1_displacement"].empty() &&
          std::fabs(H["wall0_displacement"].back()) + std::fabs(H["wall1_displacement"].back()) > 0) {
        double D = 0;
        if (!rawDiameter.empty()) {
          D = parseLength(rawDiameter, "--raw-diameter");
          if (!(D > 0)) throw InputError("--raw-diameter: expected a positive length");
        } else {  // the CT hull's extent along x
          D = boundingGrid(hull).dims[0] * h;
        }
        CompressionHistory ch;
        ch.displacementA = H["wall0_displacement"];
        ch.displacementB = H["wall1_displacement"];
        for (const auto& [w, out] : {std::pair{"wall0", &ch.forceA}, std::pair{"wall1", &ch.forceB}}) {
          const auto& fx = H[std::string(w) + "_force_x"];
          const auto& fy = H[std::string(w) + "_force_y"];
          const auto& fz = H[std::string(w) + "_force_z"];
          for (std::size_t k = 0; k < fx.size() && k < fy.size() && k < fz.size(); ++k)
            out->push_back(std::sqrt(fx[k] * fx[k] + fy[k] * fy[k] + fz[k] * fz[k]));
        }
        ch.brokenBonds = H["broken_bonds"];
        ch.contactFraction = H["contact_particle_fraction"];
        ch.brokenPerContactParticle = H["broken_bonds_per_contact_particle"];
        ch.brokenPerOtherParticle = H["broken_bonds_per_other_particle"];
        comp = compressionCurve(ch, double(m.intact.size()), D);
        const CompressionCurve& c = *comp;
        Json cj;
        cj["raw_diameter_m"] = D;
        cj["bonds"] = m.intact.size();
        cj["peak_force_N"] = c.peakForce;
        cj["peak_strain"] = c.peakStrain;
        cj["final_strain"] = c.finalStrain;
        cj["final_broken_fraction"] = c.finalBrokenFraction;
        cj["broken_fraction_per_percent_strain"] = c.brokenPerPercent;
        cj["mean_broken_fraction_per_percent_strain"] = c.meanBrokenPerPercent;
        cj["contact_particle_fraction_start"] = c.contactFraction.empty() ? 0.0 : c.contactFraction.front();
        cj["contact_particle_fraction_end"] = c.contactFraction.empty() ? 0.0 : c.contactFraction.back();
        cj["broken_bonds_ratio_contact_to_other"] = c.brokenRatioContactToOther;
        cj["csv"] = "force_displacement.csv";
        j["compression"] = cj;
        std::string text = "strain,platen_displacement_m,force_N,broken_fraction,contact_particle_fraction\n";
        char line[200];
        for (std::size_t k = 0; k < c.strain.size(); ++k) {
          std::snprintf(line, sizeof line, "%.9g,%.9g,%.9g,%.9g,%.9g\n", c.strain[k], c.strain[k] * D, c.force[k],
                        c.brokenFraction[k], c.contactFraction[k]);
          text += line;
        }
        stage(dir / "force_displacement.csv", text);
      }
    }
    const std::string metrics = j.dump(2) + "\n";
    if (!app::gGlobal.quiet || printJson) std::fputs(metrics.c_str(), stdout);
    stage(dir / "metrics.json", metrics);

    // report.html: one self-contained file (inline SVG plots, embedded PNG slices).
    using report::Series;
    std::ostringstream html;
    html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>porecompare: " << report::escape(modelFile)
         << "</title><style>body{font-family:sans-serif;margin:20px;max-width:1300px}table{border-collapse:collapse}"
            "td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}figure{display:inline-block;margin:6px}"
            "figcaption{font-size:12px}</style></head><body>\n";
    html << "<h1>porecompare</h1><p>model <code>" << report::escape(modelFile) << "</code>"
         << (m.snapshot.empty() ? "" : " snapshot " + m.snapshot + " (t = " + std::to_string(m.time) + " s)")
         << " against <code>" << report::escape(ct.source) << "</code>, voxel " << h * 1e6 << " &micro;m, "
         << g.dims[0] << " &times; " << g.dims[1] << " &times; " << g.dims[2]
         << " voxels. Definitions: docs/porecompare.md.</p>\n<table><tr><th></th><th>CT</th><th>model</th></tr>";
    const auto row = [&](const char* name, double a, double b) {
      char t[160];
      std::snprintf(t, sizeof t, "<tr><td style=\"text-align:left\">%s</td><td>%.4f</td><td>%.4f</td></tr>", name, a, b);
      html << t;
    };
    row("porosity in the hull", pc.porosity, pm.porosity);
    row("open porosity", pc.openPorosity, pm.openPorosity);
    row("with particle porosity", pc.porosity, j["porosity_model_with_particle_porosity"].get<double>());
    row("pore d10 [&micro;m]", sc.d10 * 1e6, sm.d10 * 1e6);
    row("pore d50 [&micro;m]", sc.d50 * 1e6, sm.d50 * 1e6);
    row("pore d90 [&micro;m]", sc.d90 * 1e6, sm.d90 * 1e6);
    html << "</table><p>Dice of the pore masks in the hull: " << d << ". Fragments (intact-bond components): "
         << fr.count() << ", the largest holding " << 100 * fr.largestFraction() << " % of the "
         << (m.mass.empty() ? "particles" : "mass") << ", " << fr.singles() << " single particles.</p>\n";
    html << "<h2>Profiles and pore sizes</h2>\n";
    html << report::svgPlot({{"CT", "#555", scaled(pc.radial.centre, 1e3), pc.radial.porosity},
                             {"model", "#d9822b", scaled(pm.radial.centre, 1e3), pm.radial.porosity}},
                            "radial porosity profile", "distance from the axis [mm]", "porosity");
    html << report::svgPlot({{"CT", "#555", scaled(pc.axial.centre, 1e3), pc.axial.porosity},
                             {"model", "#d9822b", scaled(pm.axial.centre, 1e3), pm.axial.porosity}},
                            "axial porosity profile", "z [mm]", "porosity");
    const auto psd = [](const PoreSizes& s) {
      std::vector<double> x;
      for (std::size_t b = 0; b + 1 < s.binEdges.size(); ++b) x.push_back(0.5e6 * (s.binEdges[b] + s.binEdges[b + 1]));
      return x;
    };
    html << report::svgPlot({{"CT", "#555", psd(sc), sc.volumeFraction}, {"model", "#d9822b", psd(sm), sm.volumeFraction}},
                            "pore-size distribution (local thickness)", "pore diameter [um]", "volume fraction");
    html << "<h2>Slices</h2><p>model: particles orange, bonds green, pores blue; CT: solid grey, pores blue; "
            "white: outside the hull (each side's own, --model-hull).</p>\n";
    const int yc = int(std::lround((pc.axisY - g.origin[1]) / h)), zc = g.dims[2] / 2;
    const int stepA = std::max(1, (g.dims[2] + 639) / 640), stepR = std::max(1, (g.dims[0] + 399) / 400);
    for (const auto& [plane, index, step, name] :
         {std::tuple{0, std::clamp(yc, 0, g.dims[1] - 1), stepA, "axial slice (x-z, through the axis)"},
          std::tuple{1, zc, stepR, "radial slice (x-y, mid-length)"}}) {
      const SliceImage a = slice(g, plane, index, step, modelHullMask, &v.particle, &v.bond, nullptr);
      const SliceImage b = slice(g, plane, index, step, hull, nullptr, nullptr, &ct.solid);
      html << "<figure>" << report::pngImg(a.rgb, a.w, a.h, std::string("model ") + name) << "<figcaption>model, " << name
           << "</figcaption></figure><figure>" << report::pngImg(b.rgb, b.w, b.h, std::string("CT ") + name)
           << "<figcaption>CT, " << name << "</figcaption></figure>\n";
    }
    if (!results.empty()) {
      const auto hist = readHistory(results, {"time", "mass_ratio", "core_temperature", "surface_temperature",
                                              "broken_bonds", "fragments", "largest_fragment_fraction",
                                              "wall1_force_x"});
      std::map<std::string, std::vector<double>> H(hist.begin(), hist.end());
      if (H.count("time")) {
        html << "<h2>History of the run</h2>\n";
        const std::vector<double>& t = H["time"];
        if (H.count("mass_ratio"))
          html << report::svgPlot({{"m/m0", "#1f77b4", t, H["mass_ratio"]}}, "mass ratio", "t [s]", "m / m0");
        if (H.count("core_temperature"))
          html << report::svgPlot({{"core", "#d62728", t, H["core_temperature"]},
                                   {"surface", "#ff7f0e", t, H["surface_temperature"]}},
                                  "temperatures", "t [s]", "T [K]");
        if (H.count("broken_bonds"))
          html << report::svgPlot({{"broken bonds", "#2ca02c", t, H["broken_bonds"]}}, "broken bonds", "t [s]", "bonds");
        if (H.count("fragments"))
          html << report::svgPlot({{"fragments", "#8c564b", t, H["fragments"]}}, "fragments", "t [s]", "count");
        if (H.count("wall1_force_x"))
          html << report::svgPlot({{"platen force", "#9467bd", t, H["wall1_force_x"]}}, "force on wall 1 (x)", "t [s]",
                                  "F [N]");
      }
    }
    if (comp) {
      const CompressionCurve& c = *comp;
      html << "<h2>Radial compression</h2><p>Strain = the platens' summed displacement / raw diameter ("
           << j["compression"]["raw_diameter_m"].get<double>() * 1e3 << " mm). Peak force " << c.peakForce << " N at "
           << 100 * c.peakStrain << " % strain; " << 100 * c.finalBrokenFraction << " % of the bonds broken at "
           << 100 * c.finalStrain << " % strain, " << 100 * c.meanBrokenPerPercent
           << " % per 1 % strain on average; broken bonds per particle with a significant contact force / per other "
              "particle at the end: "
           << c.brokenRatioContactToOther << ". Data: force_displacement.csv.</p>\n";
      html << report::svgPlot({{"platen force", "#9467bd", c.strain, c.force}}, "force-displacement", "strain", "F [N]");
      html << report::svgPlot({{"broken bonds", "#2ca02c", c.strain, c.brokenFraction}}, "broken bonds", "strain",
                              "fraction of the bonds");
      html << report::svgPlot({{"contact particles", "#e377c2", c.strain, c.contactFraction}},
                              "particles with a significant particle-particle force", "strain", "fraction");
    }
    html << "</body></html>\n";
    stage(dir / "report.html", html.str());
    for (const auto& o : staged) o->commit();
    folder.keep();
    return kExitOk;
  });
}
