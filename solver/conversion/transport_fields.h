#pragma once
// The one list of what a transport state carries across a restart: every evolving per-particle and
// per-bond field of TransportState with its dataset name and unit, and every scalar (balances,
// clocks, the surface triggers). The checkpoint writer, reader and checksum
// (solver/io/results_checkpoint.cpp) and the restore into a fresh state (run_thermal.cpp) walk it
// (f receives a member pointer: s.*member is the field of a state s),
// so a new field is added here once. The order is the file's and the checksum's: append, never
// reorder (a reordered list would reject every earlier checkpoint's checksum).
//
// What is not listed is rebuilt from the scene at a restart: the t = 0 references (mass0,
// moisture0, biomass0, radius0, bondRadius0, bondLength0), the bond pairs (the mechanics'), the
// positions (the mechanics') and areaScale.
#include <cstdint>
#include <vector>

#include "solver/conversion/transport.h"

namespace pbpm {

enum class FieldOn { Particle, Bond };

// f(name, unit, member pointer, FieldOn, optional): optional fields may be missing from older
// files (char_onset_time: empty means "no onset yet" for every particle) and are not written
// while empty (pending_area0: none pending).
template <class F>
void forEachTransportFieldMember(F&& f) {
  using S = TransportState;
  f("temperature", "K", &S::temperature, FieldOn::Particle, false);
  f("moisture_mass", "kg", &S::moisture, FieldOn::Particle, false);
  f("biomass_mass", "kg", &S::biomass, FieldOn::Particle, false);
  f("char_mass", "kg", &S::charMass, FieldOn::Particle, false);
  f("porosity", "1", &S::porosity, FieldOn::Particle, false);
  f("radius", "m", &S::radius, FieldOn::Particle, false);
  f("external_area", "m^2", &S::externalArea, FieldOn::Particle, false);
  f("area0", "m^2", &S::area0, FieldOn::Particle, false);
  f("bond_radius", "m", &S::bondRadius, FieldOn::Bond, false);
  f("bond_length", "m", &S::bondLength, FieldOn::Bond, false);
  f("bond_intact", "1", &S::bondIntact, FieldOn::Bond, false);
  f("char_onset_time", "s", &S::charOnset, FieldOn::Particle, true);
  f("pending_area0", "m^2", &S::pendingArea0, FieldOn::Particle, true);  // empty: no lagged update pending
}

// f(name, member pointer, optional): the scalars (attributes of /checkpoint/transport). Optional
// ones may be missing from older files (then 0) and enter the checksum only when not 0, so that
// older checkpoints keep their checksums.
template <class F>
void forEachTransportScalarMember(F&& f) {
  using S = TransportState;
  f("time", &S::time, false);
  f("step", &S::step, false);
  f("heat_in", &S::heatIn, false);
  f("sensible", &S::sensible, false);
  f("latent", &S::latent, false);
  f("reaction", &S::reaction, false);
  f("evaporated", &S::evaporated, false);
  f("volatiles", &S::volatiles, false);
  f("last_limit", &S::lastLimit, false);
  f("surface_broken", &S::surfaceBroken, false);
  f("surface_time", &S::surfaceTime, false);
  f("sub_steps", &S::subSteps, true);
}

}  // namespace pbpm
