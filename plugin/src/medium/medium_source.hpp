#pragma once
// The grids of a VDB file as GridMedium reads them, whichever reader decodes the file:
// pyre's own decoder (medium_source_native.cpp) or OpenVDB (medium_source_openvdb.cpp).
#include "pyre/core/error.hpp"
#include "pyre/core/vec3.hpp"
#include "io/vdb_decoder.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace pyre::detail {

// Where the dense lattice sits: an index box of the reference grid (the first one read).
struct LatticePlacement {
    std::string reference_grid;
    VdbIndexBox box;
    double voxel_size_m = 0.0;
    Vec3 world_origin;  // centre of voxel box.min
};

class MediumSource {
  public:
    virtual ~MediumSource() = default;
    virtual const std::string& path() const = 0;
    // The value type of grid `name` ("float", "vec3s", ...); empty when there is none.
    virtual std::string value_type(const std::string& name) const = 0;
    // "name (type)" for every grid of the file, comma separated (for error messages).
    virtual std::string describe_grids() const = 0;
    // Metadata `key` of grid `grid`, or of the file when `grid` is empty; monostate
    // when absent.
    virtual VdbMetaValue metadata(const std::string& grid, const std::string& key) const = 0;
    // The union of the active boxes of `grids` in the first one's index space. Throws
    // Error(InputFile) when a grid's voxels are not axis-aligned cubes.
    virtual LatticePlacement placement(const std::vector<std::string>& grids) const = 0;
    // Grid `grid`'s values at the lattice's voxel centres (see VdbDecoder::fill for the
    // layout and the zero background): resampled trilinearly when its transform is not
    // the reference's.
    virtual void fill(const std::string& grid, const LatticePlacement& frame, float* dst,
                      std::size_t stride, std::size_t offset, float scale) const = 0;
    // Index boxes, in the reference grid's index space (as frame.box), outside which
    // fill(grid, …) writes zero: the grid's leaves and tiles where it lies on the
    // reference lattice and its background is zero; else the whole box of `frame`.
    virtual std::vector<VdbIndexBox> node_boxes(const std::string& grid, const LatticePlacement& frame) const {
        (void)grid;
        return {frame.box};
    }
    // The sparse build's fill: the values fill(grid, frame) would write at the index
    // points o + [0, 9)³ of each origin o in `origins` (multiples of 8, in the reference
    // grid's index space), window after window, z, y, x (x fastest), each point's values
    // at dst[point·stride + offset]; points outside frame.box are left as they are.
    // Only where fills_windows(grid, frame); else the caller fills dense blocks.
    virtual bool fills_windows(const std::string& grid, const LatticePlacement& frame) const {
        (void)grid, (void)frame;
        return false;
    }
    virtual void fill_windows(const std::string& grid, const LatticePlacement& frame,
                              const std::vector<std::array<int, 3>>& origins, float* dst, std::size_t stride,
                              std::size_t offset, float scale) const {
        (void)grid, (void)frame, (void)origins, (void)dst, (void)stride, (void)offset, (void)scale;
    }
    // The memory fill(grid, frame) allocates while it runs (a resampled grid's values
    // decoded over the box its samples read); 0 when it writes straight into dst.
    virtual std::uint64_t fill_scratch_bytes(const std::string& grid, const LatticePlacement& frame) const {
        (void)grid;
        (void)frame;
        return 0;
    }
};

// "name (type)" for each (name, value type), comma separated; "no grids" for none.
// Both readers' error messages list a file's grids this way.
std::string describe_grid_list(const std::vector<std::pair<std::string, std::string>>& grids);

// A numeric metadata value (float, double, integer, or a string that parses as a number).
std::optional<double> numeric_value(const VdbMetaValue& value);
// A string metadata value, or empty.
std::string string_value(const VdbMetaValue& value);
// A vec3d metadata value.
std::optional<Vec3> vec3_value(const VdbMetaValue& value);

// The error for a grid whose voxels are rotated, non-uniform or on a non-linear map.
Error not_axis_aligned(const std::string& path, const std::string& grid);

// The voxel sizes a medium accepts: finite and within [kMinVoxelSize_m,
// kMaxVoxelSize_m]. Beyond them the file is corrupt or its units are wrong, and the
// box, step and camera built from them would be meaningless.
inline constexpr double kMinVoxelSize_m = 1e-9;  // 1 nm
inline constexpr double kMaxVoxelSize_m = 1e6;   // 1000 km
// Throws pyre::Error(InputFile) naming the file, the grid and the size when one of
// the voxel's edge lengths is not a finite length in that range.
void require_voxel_size(const std::string& path, const std::string& grid, const double (&size_m)[3]);

}  // namespace pyre::detail
