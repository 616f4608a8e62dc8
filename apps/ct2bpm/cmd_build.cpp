// ct2bpm build: CT volume (or the phantom, or a .vdb mask) -> bonded-particle structure of
// Sect. 2.2.2 -> structure.h5 (+ .xdmf), optionally the voxelized structure as .vdb.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "apps/ct2bpm/commands.h"
#include "apps/ct2bpm/report.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "common/progress.h"
#include "common/sha256.h"
#include "imaging/vdb_io.h"
#include "structure/build_config.h"
#include "structure/interrupted.h"
#include "structure/pipeline.h"
#include "structure/structure_io.h"

namespace pbpm::app {
namespace {

namespace fs = std::filesystem;

bool endsWith(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

// SHA-256 of what the structure was built from, and what exactly was hashed.
std::pair<std::string, std::string> sourceHash(const MaskSource& src, const BitMask& solid) {
  auto maskBits = [&] { return sha256Hex(solid.words.data(), solid.words.size() * sizeof(std::uint64_t)); };
  if (!src.mask.empty()) return {sha256File(src.mask), "file"};
  if (!src.cylinder.empty()) return {maskBits(), "solid mask bits (synthetic cylinder " + src.cylinder + ")"};
  if (src.ct.empty()) return {maskBits(), "solid mask bits (built-in phantom)"};
  const fs::path p(src.ct);
  std::error_code ec;
  if (fs::is_regular_file(p, ec)) return {sha256File(src.ct), "file"};
  if (fs::is_directory(p, ec)) {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(p, ec))
      if (e.is_regular_file()) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    std::string lines;
    for (const auto& f : files) lines += sha256File(f.string()) + "  " + f.filename().string() + "\n";
    return {sha256Hex(lines.data(), lines.size()), "folder: SHA-256 of the '<sha256>  <name>' lines of its files in name order"};
  }
  return {maskBits(), "solid mask bits (slice pattern)"};
}

std::string g17(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

Json stepTimes(const BuildReport& rep, const MaskSource::Result& r, double write) {
  Json t;
  t["load"] = r.seconds[0];
  t["binarize"] = r.seconds[1];
  t["specks"] = r.seconds[2];
  for (const auto& s : rep.steps) t[s.name] = s.seconds;
  t["write"] = write;
  return t;
}

Json stepCpu(const BuildReport& rep) {
  Json t;
  for (const auto& s : rep.steps) t[s.name] = s.cpuSeconds;
  return t;
}

}  // namespace

Runner addBuildCommand(CLI::App& app) {
  struct Opts {
    MaskSource src;
    std::string out, json, vdb, config;
    std::map<std::string, std::string> values;
    std::map<std::string, CLI::Option*> given;
  };
  auto o = std::make_shared<Opts>();
  o->src.addOptions(app, true);
  app.add_option("--out", o->out, "structure file (.h5); the .xdmf sidecar goes next to it")->required();
  app.add_option("--config", o->config, "TOML file of generator parameters (options given here override it)");
  app.add_option("--json", o->json, "write the summary as JSON");
  app.add_option("--vdb", o->vdb, "also write the voxelized structure (particle and bond masks, .vdb)");
  const BuildParams defaults;
  for (const ParamInfo& info : parameterList()) {
    std::string names = "--" + info.key;
    if (!info.alias.empty() && info.alias != info.key) names += ",--" + info.alias;
    std::string help = info.help + " (default " + getParameter(defaults, info.key) + ")";
    if (!info.choices.empty()) {
      help += "; one of";
      for (const auto& c : info.choices) help += " " + c;
    }
    o->given[info.key] = app.add_option(names, o->values[info.key], help)->group("Generator parameters");
  }
  return [o] {
    // everything that can be checked before the (long) load and build
    if (!endsWith(o->out, ".h5")) throw InputError("--out " + o->out + ": expected a .h5 file name");
    requireWritableParent(o->out, "--out");
    if (!o->vdb.empty()) {
      if (!endsWith(o->vdb, ".vdb")) throw InputError("--vdb " + o->vdb + ": expected a .vdb file name");
      requireWritableParent(o->vdb, "--vdb");
    }
    if (!o->json.empty()) requireWritableParent(o->json, "--json");
    BuildParams p;
    if (!o->config.empty()) applyConfigFile(p, o->config);
    for (const auto& [key, opt] : o->given)
      if (opt->count() > 0) setParameter(p, key, o->values.at(key), "--" + key);
    validate(p);

    const auto r = o->src.load();
    if (r.solid.countOn() == 0) throw InputError(r.source + ": the solid mask is empty; expected solid voxels");
    const auto [sha, shaOf] = sourceHash(o->src, r.solid);

    BuildReport rep;
    BuildVoxels vox;
    Structure s;
    try {
      Progress progress("build", gGlobal.quiet);
      s = buildStructure(r.solid, p, &rep, o->vdb.empty() ? nullptr : &vox, &progress);
      throwIfCancelled("build");
    } catch (const Interrupted& e) {
      std::fprintf(stderr, "ct2bpm: %s; nothing was written\n", e.what());
      std::exit(kExitInternal);
    }
    // provenance: every parameter, the seed, the source and its checksum, the main results
    s.attributes = parameterAttributes(p);
    s.attributes["generator"] = "ct2bpm build (PelletBPM, Sect. 2.2.2 structure generator)";
    s.attributes["source"] = r.source;
    s.attributes["source_sha256"] = sha;
    s.attributes["source_sha256_of"] = shaOf;
    s.attributes["solid_mask_sha256"] = sha256Hex(r.solid.words.data(), r.solid.words.size() * sizeof(std::uint64_t));
    s.attributes["source_threshold"] = g17(r.threshold);
    s.attributes["source_threshold_method"] = r.thresholdMethod;
    s.attributes["source_dims"] = std::to_string(r.solid.geom.dims[0]) + " " + std::to_string(r.solid.geom.dims[1]) +
                                  " " + std::to_string(r.solid.geom.dims[2]);
    s.attributes["result.hull"] = rep.hull;
    s.attributes["result.hull_volume"] = g17(rep.hullVolume);
    s.attributes["result.bond_max_gap"] = g17(rep.bondMaxGap);  // m^3: bpm-run's structure.bulk_density needs it
    s.attributes["result.packing_porosity"] = g17(rep.packing.porosity);
    s.attributes["result.packing_mean_overlap_r"] = g17(rep.packing.meanOverlap);
    s.attributes["result.packing_max_overlap_r"] = g17(rep.packing.maxOverlap);
    s.attributes["result.flux_before"] = g17(rep.normalize.fluxBefore[0]) + " " + g17(rep.normalize.fluxBefore[1]) +
                                         " " + g17(rep.normalize.fluxBefore[2]);
    s.attributes["result.flux_after"] = g17(rep.normalize.fluxAfter[0]) + " " + g17(rep.normalize.fluxAfter[1]) + " " +
                                        g17(rep.normalize.fluxAfter[2]);

    const auto tw = std::chrono::steady_clock::now();
    writeStructure(s, o->out);
    if (!o->vdb.empty()) {
      try {
        VdbWriteOptions vo;
        vo.density = false;
        vo.meta["source"] = r.source;
        vo.meta["structure"] = o->out;
        writeMasksVdb(o->vdb, {{"particle", &vox.particle}, {"bond", &vox.bond}}, vo);
      } catch (...) {
        // all or nothing: a failed .vdb takes the structure file with it
        std::error_code ec;
        fs::remove(o->out, ec);
        fs::remove(fs::path(o->out).replace_extension(".xdmf"), ec);
        throw;
      }
    }
    const double write = std::chrono::duration<double>(std::chrono::steady_clock::now() - tw).count();

    Json j;
    j["command"] = "build";
    j["source"] = r.source;
    j["source_sha256"] = sha;
    j["out"] = o->out;
    if (!o->vdb.empty()) j["vdb"] = o->vdb;
    j["seed"] = p.seed;
    j["dims"] = r.solid.geom.dims;
    j["voxel_size_m"] = r.solid.geom.voxel_size;
    j["hull"] = {{"kind", rep.hull}, {"volume_m3", rep.hullVolume}, {"voxels", rep.hullVoxels}};
    const PackingResult& pk = rep.packing;
    j["packing"] = {{"particles", pk.count},
                    {"porosity_target", p.packing.porosity},
                    {"porosity", pk.porosity},
                    {"iterations", pk.iterations},
                    {"converged", pk.converged},
                    {"stalled", pk.stalled},
                    {"contacts", pk.contacts},
                    {"mean_overlap_r", pk.meanOverlap},
                    {"max_overlap_r", pk.maxOverlap},
                    {"wall_contacts", pk.wallContacts},
                    {"mean_wall_overlap_r", pk.meanWallOverlap},
                    {"max_wall_overlap_r", pk.maxWallOverlap}};
    j["porosity_in_hull"] = {{"ct", rep.ctPorosity},
                             {"packing_voxels", rep.packingVoxelPorosity},
                             {"structure_particles", rep.structureParticlePorosity},
                             {"structure", rep.structurePorosity}};
    j["carving"] = {{"deleted", rep.carvedParticles}, {"particles", rep.particles}};
    j["bonding"] = {{"bonds", rep.bondsFound}, {"ratio", rep.bondRatioFound}, {"max_gap_m", rep.bondMaxGap}};
    j["trimming"] = {{"reduced", rep.bondsReduced}, {"deleted", rep.bondsDeleted}, {"empty", rep.bondsEmpty},
                     {"bonds", rep.bonds}, {"ratio", rep.bondRatio}};
    const NormalizeResult& nr = rep.normalize;
    j["normalization"] = {{"mode", getParameter(p, "normalize.mode")},
                          {"flux_before", nr.fluxBefore},
                          {"flux_after", nr.fluxAfter},
                          {"lambda", nr.lambda},
                          {"converged", nr.converged},
                          {"evaluations", nr.evaluations},
                          {"capped_bonds", nr.capped},
                          {"region_voxels", nr.regionVoxels},
                          {"bond_radius_mean_m", rep.bondRadiusMean},
                          {"bond_radius_min_m", rep.bondRadiusMin},
                          {"bond_radius_max_m", rep.bondRadiusMax},
                          {"bond_radius_mean_by_axis_m", rep.bondRadiusMeanByAxis}};
    j["surface"] = {{"boundary_voxels", rep.boundaryVoxels},
                    {"external_area_m2", rep.externalArea},
                    {"particles_with_area", rep.surfaceParticles}};
    j["particles"] = s.particleCount();
    j["bonds"] = s.bondCount();
    j["bond_ratio"] = rep.bondRatio;
    j["seconds"] = stepTimes(rep, r, write);
    j["cpu_seconds"] = stepCpu(rep);
    emitReport(j, o->json);
    if (!pk.converged)
      std::fprintf(stderr, "ct2bpm: note: packing stopped at mean overlap %.3g r (target %.3g r)\n", pk.meanOverlap,
                   p.packing.targetMeanOverlap);
    if (!nr.converged && p.normalize.mode != NormalizeParams::Mode::Off)
      std::fprintf(stderr,
                   "ct2bpm: note: flux normalization did not reach 1 +- %.3g on every axis (after: %.4f %.4f %.4f); "
                   "bonds at their trimming caps cannot grow\n",
                   p.normalize.tolerance, nr.fluxAfter[0], nr.fluxAfter[1], nr.fluxAfter[2]);
  };
}

}  // namespace pbpm::app
