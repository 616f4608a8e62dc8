// The conversion tables of a scene file: [thermal], [chemistry], [shrinkage] (docs/scene.md).
#include "solver/io/scene_toml_reader.h"

namespace pbpm::scene_toml_detail {

// [thermal], [chemistry], [shrinkage] (docs/scene.md "Conversion"): only read when their module is on.
void readConversion(Reader& top, RunConfig& c) {
  ThermalSettings& t = c.scene.thermal;
  ConversionLaws& L = t.laws;
  const toml::table* th = top.table("thermal");
  const toml::table* ch = top.table("chemistry");
  const toml::table* sh = top.table("shrinkage");
  if (th && !t.thermal) top.failText("thermal", "[thermal] given but physics.thermal is false");
  if (ch && !t.chemistry) top.failText("chemistry", "[chemistry] given but physics.chemistry is false");
  if (sh && !t.shrinkage) top.failText("shrinkage", "[shrinkage] given but physics.shrinkage is false");
  if (!t.thermal) return;
  if (!th) throw InputError(top.where() + ": [thermal] is missing; physics.thermal = true needs bed_temperature and dt or dt_fraction_of_limit");
  Reader r(*th, "thermal", top.where());
  const auto dt = r.optNumber("dt", kPositive);
  const auto frac = r.optNumber("dt_fraction_of_limit", Range{0, 1, true, false});
  if (dt && frac) r.failText("dt", "give either dt or dt_fraction_of_limit, not both");
  t.dt = dt.value_or(0.0);
  t.dtFractionOfLimit = frac.value_or(t.dtFractionOfLimit);
  t.allowAboveLimit = r.boolean("allow_above_limit", t.allowAboveLimit);
  t.initialTemperature = r.number("initial_temperature", t.initialTemperature, kPositive);
  t.moistureFraction = r.number("moisture_fraction", t.moistureFraction, Range{0, 1, false, true});
  const auto bed = r.optNumber("bed_temperature", kPositive);
  if (!bed) r.failText("bed_temperature", "missing; expected the bed temperature T_bed (K)");
  L.external.bedTemperature = *bed;
  L.external.convection = r.number("convection", L.external.convection, kNonNegative);
  L.external.radiation = r.boolean("radiation", L.external.radiation);
  L.external.emissivitySurface = r.number("surface_emissivity", L.external.emissivitySurface, Range{0, 1, true, false});
  const double ep = r.number("particle_emissivity", 0.9, Range{0, 1, true, true});
  const double backScatter = r.number("back_scatter", 0.667, kPositive);
  const toml::node* eb = r.get("bed_emissivity");
  const bool eq32 = eb && eb->is_string() && *eb->value<std::string>() == "eq32";
  if (eq32) L.external.emissivityBed = bulkEmissivity(ep, backScatter);
  else if (eb) L.external.emissivityBed = r.numberOf("bed_emissivity", *eb, Range{0, 1, true, false});
  if (!eq32 && (r.has("particle_emissivity") || r.has("back_scatter")))
    r.failText(r.has("particle_emissivity") ? "particle_emissivity" : "back_scatter",
               "used only with bed_emissivity = \"eq32\" (Eq. 32); expected that or neither key");
  if (const toml::node* n = r.get("heat_capacity")) {
    if (n->is_string() && *n->value<std::string>() == "table1") L.species.heatCapacity = HeatCapacityLaw::Table1;
    else if (n->is_string()) r.fail("heat_capacity", *n, "'table1' or a constant c in J/(kg K) > 0");
    else {
      L.species.heatCapacity = HeatCapacityLaw::Constant;
      L.species.constantHeatCapacity = r.numberOf("heat_capacity", *n, kPositive);
    }
  }
  L.species.moistureHeatCapacity = r.number("moisture_heat_capacity", L.species.moistureHeatCapacity, kPositive);
  if (L.species.heatCapacity == HeatCapacityLaw::Constant && r.has("moisture_heat_capacity"))
    r.failText("moisture_heat_capacity", "a constant heat_capacity applies to every species; expected no "
                                         "moisture_heat_capacity with it (or heat_capacity = \"table1\")");
  L.species.biomassConductivity = r.number("biomass_conductivity", L.species.biomassConductivity, kNonNegative);
  L.species.charConductivity = r.number("char_conductivity", L.species.charConductivity, kNonNegative);
  const std::string area = r.string("external_area", "structure");
  if (area == "structure" || area == "given") t.areaSource = AreaSource::Given;
  else if (area == "sphere") t.areaSource = AreaSource::Sphere;
  else if (area == "detect") t.areaSource = AreaSource::Detect;
  else r.fail("external_area", *r.get("external_area"), "'structure' (the structure's / particles' external_area), "
              "'sphere' (4 pi r0^2) or 'detect' (the surface detection at the start)");
  t.externalAreaTotal = r.number("external_area_total", 0.0, kNonNegative);
  if (t.areaSource == AreaSource::Detect && t.externalAreaTotal > 0)
    r.failText("external_area_total", "scales given areas; expected none with external_area = \"detect\"");
  t.surfaceUpdateBrokenBonds = r.count("surface_update_broken_bonds", 0, 0);
  t.surfaceUpdateBrokenFraction = r.number("surface_update_broken_fraction", 0.0, Range{0, 1, false, false});
  if (t.surfaceUpdateBrokenBonds && t.surfaceUpdateBrokenFraction > 0)
    r.failText("surface_update_broken_fraction", "give surface_update_broken_bonds or surface_update_broken_fraction, not both");
  t.surfaceUpdateInterval = r.number("surface_update_interval", 0.0, kNonNegative);
  t.surfaceUpdateLag = r.count("surface_update_lag", 0, 0);
  t.surfaceVoxelSize = r.number("surface_voxel_size", t.surfaceVoxelSize, kPositive);
  t.surfaceProbeDiameter = r.number("surface_probe_diameter", t.surfaceProbeDiameter, kPositive);
  if ((t.surfaceUpdateBrokenBonds || t.surfaceUpdateBrokenFraction > 0 || t.surfaceUpdateInterval > 0) && !t.mechanics)
    r.failText(t.surfaceUpdateBrokenBonds ? "surface_update_broken_bonds"
               : t.surfaceUpdateBrokenFraction > 0 ? "surface_update_broken_fraction" : "surface_update_interval", "surface updates need physics.mechanics = true (without mechanics "
                                              "nothing breaks and the pellet keeps its shape)");
  r.finish({"dt", "dt_fraction_of_limit", "allow_above_limit", "initial_temperature", "moisture_fraction",
            "bed_temperature", "convection", "radiation", "surface_emissivity", "particle_emissivity", "back_scatter",
            "bed_emissivity", "heat_capacity", "moisture_heat_capacity", "biomass_conductivity", "char_conductivity",
            "external_area", "external_area_total", "surface_update_broken_bonds", "surface_update_broken_fraction", "surface_update_interval", "surface_update_lag",
            "surface_voxel_size", "surface_probe_diameter"});
  if (ch) {
    Reader q(*ch, "chemistry", top.where());
    L.drying.vaporizationTemperature = q.number("vaporization_temperature", L.drying.vaporizationTemperature, kPositive);
    L.drying.heat = q.number("drying_heat", L.drying.heat, kPositive);
    PyrolysisParams& k = L.pyrolysis;
    k.heat = q.number("devolatilization_heat", k.heat);
    k.charFrequency = q.number("char_frequency", k.charFrequency, kNonNegative);
    k.charActivation = q.number("char_activation", k.charActivation, kNonNegative);
    k.tarFrequency = q.number("tar_frequency", k.tarFrequency, kNonNegative);
    k.tarActivation = q.number("tar_activation", k.tarActivation, kNonNegative);
    k.gasFrequency = q.number("gas_frequency", k.gasFrequency, kNonNegative);
    k.gasActivation = q.number("gas_activation", k.gasActivation, kNonNegative);
    q.finish({"vaporization_temperature", "drying_heat", "devolatilization_heat", "char_frequency", "char_activation",
              "tar_frequency", "tar_activation", "gas_frequency", "gas_activation"});
  }
  if (sh) {
    Reader q(*sh, "shrinkage", top.where());
    t.shrink.alpha = q.number("alpha", t.shrink.alpha, Range{0, 1, false, true});
    t.shrink.initialPorosity = q.number("initial_porosity", t.shrink.initialPorosity, Range{0, 1, false, true});
    q.finish({"alpha", "initial_porosity"});
  }
  t.shrink.enabled = t.shrinkage;
}

}  // namespace pbpm::scene_toml_detail
