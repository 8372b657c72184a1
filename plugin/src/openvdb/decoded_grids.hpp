#pragma once
// OpenVDB grids built from what pyre's own decoder read (io/vdb_decoder.hpp): the one
// reader of VDB files, for the commands that work on OpenVDB trees (`pyre bake`). Every
// block is decoded, and its sizes checked, by pyre before any OpenVDB structure sees a
// value: OpenVDB's reader, which trusts the sizes in a file's blocks, is not used.
#include "io/vdb_decoder.hpp"

#include <openvdb/openvdb.h>

namespace pyre::detail {

// The entries as OpenVDB metadata, every type kept: registered types as their values,
// others as UnknownMetadata (bytes kept, written back as read). Throws
// std::runtime_error naming the entry when its bytes do not fit its type.
openvdb::MetaMap::Ptr decoded_metadata(const VdbMetaRecords& records);

// Grid `grid` of `decoder` as an OpenVDB grid: name, metadata, transform (any linear
// map), background, tiles, leaves (values and active states), half-float storage.
// Throws VdbUnsupported for what the decoder does not read (value types other than
// float and vec3s, trees other than 5-4-3, non-linear maps), std::runtime_error naming
// the grid when anything is truncated or corrupt.
openvdb::GridBase::Ptr decoded_grid(const VdbDecoder& decoder, const VdbGridInfo& grid);

// An instance grid (VdbGridInfo::instance_of) sharing the tree of `parent`, its parent
// already built: its own name, metadata, transform and storage, no tree decoded.
openvdb::GridBase::Ptr decoded_instance(const VdbGridInfo& grid, const openvdb::GridBase& parent);

}  // namespace pyre::detail
