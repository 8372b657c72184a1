#pragma once
// Reading a VDB file from memory: the file is mapped and parsed in place, so the many
// small seeks and reads OpenVDB makes per leaf node cost no system calls (io::File
// reads through an std::ifstream, whose every tellg/seekg is an lseek). Only the
// selected grids are decoded.
#include <openvdb/openvdb.h>

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace pyre::detail {

struct VdbContents {
    openvdb::MetaMap::Ptr metadata;
    openvdb::GridPtrVec grids;  // the selected grids, in listing order
    // (name, value type) of every grid, in io::File's order (sorted by name when the file
    // has grid offsets, else file order).
    std::vector<std::pair<std::string, std::string>> listing;
};

// select: given the names of the file's grids (listing order), the names to read
// (empty function: all). before_trees: called once before any tree is decoded, with the
// in-memory size OpenVDB recorded for the selected grids (0 when unknown).
struct VdbReadPlan {
    std::function<std::vector<std::string>(const std::vector<std::string>& names)> select;
    std::function<void(std::size_t tree_bytes)> before_trees;
};

// Reads `path` (already checked to exist and to start with the VDB magic number).
// Throws std::exception (OpenVDB's or std::runtime_error) on any failure.
VdbContents read_vdb_mapped(const std::string& path, const VdbReadPlan& plan);

}  // namespace pyre::detail
