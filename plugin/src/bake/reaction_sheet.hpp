#pragma once
// The reaction sheet's chemiluminescence (docs/blue_core.md), baked onto the emission
// grid's voxels: which voxels the sheet {fuel = 0} can reach, its emission there, and
// its share of each spectral band. EmissionBaker::add_core puts them together.
#include <openvdb/openvdb.h>

#include <memory>
#include <string>
#include <vector>

namespace pyre::detail {

// The candidate voxels of the emission grid (transform `xf`) for the reaction sheet of
// `fuel`: those whose centres lie in a fuel voxel (or tile) near enough to the sheet
// that |φ| < ε is possible there. Throws Error(InputFile) naming `where` at a
// non-finite φ.
openvdb::MaskTree sheet_candidates(const openvdb::FloatGrid& fuel, const openvdb::math::Transform& xf, double eps,
                                   const std::string& where);

// The sheet's emission on `candidates`: per voxel w = S·δ_ε(φ)·|∇φ| (W·m⁻³·sr⁻¹, the
// sheet radiance per metre of path) into the weights, and w × `c_rgb` into the colour
// tree; voxels off the sheet left inactive. Throws Error(Numerical) naming `where` when
// w, its colour or its largest band share (× `band_k_max`) is not a finite float.
struct SheetEmission {
    std::shared_ptr<openvdb::Vec3STree> rgb;
    std::shared_ptr<openvdb::FloatTree> weight;
};

SheetEmission sheet_emission(const openvdb::FloatGrid& fuel, const openvdb::MaskTree& candidates,
                             const openvdb::math::Transform& xf, double eps, double S, const float (&c_rgb)[3],
                             double band_k_max, const std::string& where);

// Band grid b += w × `scale` × fractions[b] (the spectrum's share in the band) on the
// sheet's voxels.
void add_sheet_to_bands(const openvdb::FloatTree& weight, const std::vector<double>& fractions, double scale,
                        std::vector<openvdb::FloatGrid::Ptr>& bands);

}  // namespace pyre::detail
