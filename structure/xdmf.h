#pragma once
// XDMF 3 sidecar text for a structure file (see structure_io.h for the layout it references).
#include <string>

#include "structure/structure.h"

namespace pbpm {

// The .xdmf document for `s` stored in `h5FileName` (a name relative to the .xdmf's folder): a
// spatial collection of two grids that share one Geometry (/particles/position): "particles"
// (Polyvertex; point fields radius, external_area) and "bonds" (Polyline with 2 nodes per element
// from /bonds/pair; cell fields bond_radius, length0). The bonds grid is left out when M = 0.
std::string structureXdmf(const Structure& s, const std::string& h5FileName);

// `s` with & < > " ' replaced by their XML entities (file names inside XDMF text and attributes).
std::string xmlEscape(const std::string& s);

}  // namespace pbpm
