// The history table of results.h5 / history.csv (solver/io/results_h5.h): columns in memory and the
// standard column sets of mechanical, transport and coupled runs.
#include <stdexcept>
#include <string>

#include "solver/io/results_h5.h"

namespace pbpm {

void HistoryTable::add(const std::string& name, const std::string& unit, bool isInteger) {
  names.push_back(name);
  units.push_back(unit);
  integer.push_back(isInteger);
  columns.emplace_back(rows());
}

int HistoryTable::index(const std::string& name) const {
  for (std::size_t k = 0; k < names.size(); ++k)
    if (names[k] == name) return static_cast<int>(k);
  return -1;
}

const std::vector<double>& HistoryTable::column(const std::string& name) const {
  const int k = index(name);
  if (k < 0) throw std::out_of_range("history has no column '" + name + "'");
  return columns[k];
}

void HistoryTable::truncate(std::size_t n) {
  for (auto& c : columns)
    if (c.size() > n) c.resize(n);
}

HistoryTable makeHistoryTable(std::size_t walls) {
  HistoryTable h;
  h.add("time", "s", false);
  h.add("step", "1", true);
  h.add("kinetic_energy", "J", false);
  h.add("rotational_energy", "J", false);
  h.add("bond_energy", "J", false);
  h.add("contact_energy", "J", false);
  h.add("total_energy", "J", false);
  h.add("energy_budget", "J", false);
  h.add("broken_bonds", "1", true);
  h.add("removed_particles", "1", true);
  h.add("max_particle_force", "N", false);
  h.add("max_particle_torque", "N m", false);
  h.add("fragments", "1", true);
  h.add("largest_fragment_fraction", "1", false);
  for (std::size_t w = 0; w < walls; ++w)
    for (const char* a : {"x", "y", "z"}) h.add("wall" + std::to_string(w) + "_force_" + a, "N", false);
  for (std::size_t w = 0; w < walls; ++w) h.add("wall" + std::to_string(w) + "_displacement", "m", false);
  h.add("contact_particle_fraction", "1", false);
  h.add("broken_bonds_per_contact_particle", "1", false);
  h.add("broken_bonds_per_other_particle", "1", false);
  return h;
}

HistoryTable makeThermalHistoryTable() {
  HistoryTable h;
  h.add("time", "s", false);
  h.add("step", "1", true);
  addTransportColumns(h);
  return h;
}

void addTransportColumns(HistoryTable& h) {
  h.add("mass_ratio", "1", false);
  h.add("core_temperature", "K", false);
  h.add("surface_temperature", "K", false);
  h.add("mean_temperature", "K", false);
  h.add("min_temperature", "K", false);
  h.add("max_temperature", "K", false);
  h.add("moisture_mass", "kg", false);
  h.add("biomass_mass", "kg", false);
  h.add("char_mass", "kg", false);
  h.add("total_mass", "kg", false);
  h.add("heat_in", "J", false);
  h.add("sensible_heat", "J", false);
  h.add("latent_heat", "J", false);
  h.add("reaction_heat", "J", false);
  h.add("energy_residual", "J", false);
  h.add("external_area", "m^2", false);
  h.add("particle_volume", "m^3", false);
  h.add("transport_limit", "s", false);
}

}  // namespace pbpm
