#pragma once
// Writing a .vdb file with every write checked. OpenVDB's io::File::write does not check its
// stream: on a full disk it leaves a truncated file and reports nothing. Here the grids are written
// in io::File's own layout (seekable: grid offsets for random access and delayed loading) into a
// std::ofstream owned here, whose state is checked after the flush. Included only by the .cpp
// files that use OpenVDB already.
#include <openvdb/openvdb.h>

#include <cstdint>
#include <string>

namespace pbpm {

// Writes `grids` with file metadata `meta` and the io::COMPRESS_* flags `compression` to
// `written`; OutputError naming `target` (the name the caller commits it under) when a write fails.
void writeVdbChecked(const std::string& written, const openvdb::GridCPtrVec& grids, const openvdb::MetaMap& meta,
                     const std::string& target, std::uint32_t compression);

}  // namespace pbpm
