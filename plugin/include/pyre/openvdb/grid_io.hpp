#pragma once
// Reading and writing OpenVDB files with clear errors and atomic output.
#include "pyre/medium/grid_medium.hpp"
#include "pyre/core/output_file.hpp"

#include <openvdb/openvdb.h>

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace pyre {

// Initialise OpenVDB once (idempotent, thread-safe).
void initialize_vdb();

// A VDB file read whole or in part: the grids read and file-level metadata.
struct VdbFile {
    std::string path;
    openvdb::GridPtrVec grids;  // the grids read
    openvdb::MetaMap::Ptr metadata;
    // (name, value type) of every grid in the file, read or not; empty when the grids
    // did not come from a file (then `grids` stands for the file).
    std::vector<std::pair<std::string, std::string>> listing;

    // The grid called `name` among those read, or nullptr.
    openvdb::GridBase::Ptr find(const std::string& name) const;
    // Whether the file has a grid called `name` (read or not).
    bool has_grid(const std::string& name) const;
    // "name (type)" for every grid of the file, comma separated: for error messages.
    std::string describe_grids() const;
};

// Which grids to read, given the names of the file's grids (in file order); names the
// file lacks are ignored.
using GridSelector = std::function<std::vector<std::string>(const std::vector<std::string>& names)>;

struct VdbReadOptions {
    GridSelector select;  // empty: every grid
    // Process-wide, for command-line processes: read the trees into heap memory
    // grown at once and advised as transparent huge pages (far fewer page faults),
    // at the cost of changing malloc's tuning for the rest of the process.
    bool huge_page_heap = false;
    // How the file is read. Default: pyre's own decoder decodes every block of the
    // selected grids (each zip and blosc block inflated and its size checked) and the
    // OpenVDB trees are built from its values, so OpenVDB's reader, which trusts the
    // sizes in a file's blocks, never sees the file. Files the decoder does not read
    // (written to a stream, file formats before 222, value types other than float and
    // vec3s, trees other than 5-4-3, non-linear maps) are refused with
    // Error(InputFile). True: OpenVDB's io::File reads it instead, unchecked; only for
    // the render medium's fallback (a stream file, another format version) and for
    // benchmarks that measure OpenVDB itself (docs/reliability.md).
    bool through_openvdb = false;
};

// Reads the grids of `path` (all, or those options.select names), with the file's and
// each grid's metadata of every type. Throws pyre::Error(InputFile) naming the file and
// the reason: missing, not a VDB, truncated, corrupt, a voxel size out of range, or
// not read by pyre's decoder.
VdbFile read_vdb(const std::string& path, const VdbReadOptions& options = {});

// The float grid `name` of `file`; throws naming the file, the grid and the grids it
// has when missing, or the value type when it is not float.
openvdb::FloatGrid::Ptr require_float_grid(const VdbFile& file, const std::string& name);
// Same, for a Vec3s grid.
openvdb::Vec3SGrid::Ptr require_vec3_grid(const VdbFile& file, const std::string& name);

// The medium of grids OpenVDB has read: any linear axis-aligned transforms, each grid
// resampled onto the first one's lattice (GridMedium::from_source over an OpenVDB
// source).
GridMedium medium_from_openvdb(const VdbFile& file, const MediumOptions& options);
// The medium of `path` read through OpenVDB (medium_from_openvdb over the grids
// GridMedium::grids_needed names).
GridMedium read_medium_openvdb(const std::string& path, const MediumOptions& options);
// GridMedium::load with read_medium_openvdb as its fallback: pyre's own decoder for
// what it reads, OpenVDB for the rest.
GridMedium load_medium(const std::string& path, const MediumOptions& options);

// Writes `grids` with `metadata` to `path` atomically: to a temporary file beside it,
// renamed over `path` only when complete. Throws pyre::Error(OutputFile) naming the
// path when its directory is missing or the write fails; an existing file is untouched.
void write_vdb_atomic(const std::string& path, const openvdb::GridCPtrVec& grids,
                      const openvdb::MetaMap& metadata);

}  // namespace pyre
