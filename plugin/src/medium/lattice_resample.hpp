#pragma once
// Grids on other lattices than the medium's (another voxel size or offset, a rotated,
// sheared or non-uniformly scaled map): where their active voxels fall on the medium's
// axis-aligned lattice, and their values trilinearly interpolated at its voxel centres
// with the arithmetic of OpenVDB's BoxSampler (tools/Interpolation.h), so that an
// axis-aligned grid resamples bit for bit as through OpenVDB's reader.
//
// The error of resampling is that of one trilinear interpolation in the grid's index
// space: at most Σ_a e_a²/8 · max|∂²f/∂s_a²|, e_a the voxel edge along index axis a and
// s_a the distance along it (docs/render.md).
#include "io/vdb_decoder.hpp"

#include <array>
#include <cstddef>
#include <vector>

namespace pyre::detail {

// The medium's lattice: voxel i (an integer index) is centred at origin_m + i ⊙ h_m.
struct AxisLattice {
    std::array<double, 3> origin_m{0.0, 0.0, 0.0};
    std::array<double, 3> h_m{1.0, 1.0, 1.0};
};

// The lengths of a grid's voxel edges: the columns of its map.
std::array<double, 3> voxel_edges_m(const VdbGridInfo& grid);

// Whether the grid's voxels are axis-aligned cubes (edges equal to 1e-6).
bool has_cubic_voxels(const VdbGridInfo& grid);

// The lattice a medium is read onto: the reference grid's own when its voxels are
// axis-aligned cubes (copied exactly); else axis-aligned cubes of its shortest voxel
// edge, anchored at its index origin (every grid resampled).
AxisLattice lattice_for(const VdbGridInfo& reference);

// Whether the grid's index space is the lattice's (its values are copied).
bool on_lattice(const VdbGridInfo& grid, const AxisLattice& lattice);

// The lattice voxels that grid's index box `own` covers: the world box of its voxels
// (each widened by half a voxel; for a rotated map the box round its eight corners),
// rounded to the lattice's voxels as OpenVDB's reader places one grid on another's
// lattice (Coord::round of the corners moved half a voxel in).
VdbIndexBox box_on_lattice(const VdbGridInfo& grid, const VdbIndexBox& own, const AxisLattice& lattice);

// The lattice voxels lo + (x, y, z), 0 ≤ x < n[0] etc.
struct LatticeBlock {
    std::array<int, 3> lo{0, 0, 0};
    std::array<int, 3> n{0, 0, 0};
};

// The grid's index box that trilinear samples at the block's voxel centres read,
// within `active` widened by one voxel (outside it the grid holds its background).
// Empty when the block does not reach it.
VdbIndexBox source_box(const VdbGridInfo& grid, const AxisLattice& lattice, const LatticeBlock& block,
                       const VdbIndexBox& active);

// The grid's values decoded over `box` (VdbDecoder::fill's layout, `components`
// floats per index point) and the value everywhere outside it.
struct SourceValues {
    VdbIndexBox box;
    int components = 1;
    std::vector<float> values;
    std::array<float, 3> outside{0.0f, 0.0f, 0.0f};
};

// The grid's values at the block's voxel centres, trilinearly interpolated in its own
// index space: dst[((z·n[1] + y)·n[0] + x)·stride + offset + c] = scale · value_c.
void resample(const VdbGridInfo& grid, const SourceValues& source, const AxisLattice& lattice,
              const LatticeBlock& block, float* dst, std::size_t stride, std::size_t offset, float scale);

}  // namespace pyre::detail
