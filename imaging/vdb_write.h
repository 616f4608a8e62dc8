#pragma once
// Writing a .vdb file with every write checked. OpenVDB's io::File::write does not check its
// stream: on a full disk it leaves a truncated file and reports nothing. Here the grids go through
// an io::Stream into a std::ofstream owned by the caller's side, whose state is checked after the
// flush. Included only by the .cpp files that use OpenVDB already.
#include <openvdb/openvdb.h>

#include <string>

namespace pbpm {

// Writes `grids` with file metadata `meta` (Blosc-compressed) to `written`; OutputError naming
// `target` (the name the caller commits it under) when a write fails.
void writeVdbChecked(const std::string& written, const openvdb::GridCPtrVec& grids, const openvdb::MetaMap& meta,
                     const std::string& target);

}  // namespace pbpm
