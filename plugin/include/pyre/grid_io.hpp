#pragma once
// Reading and writing OpenVDB files with clear errors and atomic output.
#include <openvdb/openvdb.h>

#include <string>
#include <vector>

namespace pyre {

// Initialise OpenVDB once (idempotent, thread-safe).
void initialize_vdb();

// A VDB file read whole: its grids and file-level metadata.
struct VdbFile {
    std::string path;
    openvdb::GridPtrVec grids;
    openvdb::MetaMap::Ptr metadata;

    // The grid called `name`, or nullptr.
    openvdb::GridBase::Ptr find(const std::string& name) const;
    // "name (type)" for every grid, comma separated: for error messages.
    std::string describe_grids() const;
};

// Reads every grid of `path`. Throws pyre::Error(InputFile) naming the file and the
// reason: missing, not a VDB, truncated or corrupt.
VdbFile read_vdb(const std::string& path);

// The float grid `name` of `file`; throws naming the file, the grid and the grids it
// has when missing, or the value type when it is not float.
openvdb::FloatGrid::Ptr require_float_grid(const VdbFile& file, const std::string& name);
// Same, for a Vec3s grid.
openvdb::Vec3SGrid::Ptr require_vec3_grid(const VdbFile& file, const std::string& name);

// Writes `grids` with `metadata` to `path` atomically: to a temporary file beside it,
// renamed over `path` only when complete. Throws pyre::Error(OutputFile) naming the
// path when its directory is missing or the write fails; an existing file is untouched.
void write_vdb_atomic(const std::string& path, const openvdb::GridCPtrVec& grids,
                      const openvdb::MetaMap& metadata);

// A temporary name beside `path` (same directory, so rename is atomic).
std::string temporary_path_for(const std::string& path);

// Throws pyre::Error(OutputFile) when `path`'s directory does not exist.
void require_output_directory(const std::string& path);

}  // namespace pyre
