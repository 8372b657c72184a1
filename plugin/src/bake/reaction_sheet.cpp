#include "bake/reaction_sheet.hpp"

#include "pyre/colour/chemiluminescence.hpp"
#include "pyre/core/error.hpp"

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tree/LeafManager.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

namespace pyre::detail {

using openvdb::Coord;
using openvdb::FloatGrid;
using openvdb::FloatTree;
using openvdb::Vec3STree;
using FloatLeaf = FloatTree::LeafNodeType;
using Vec3SLeaf = Vec3STree::LeafNodeType;

// The candidate voxels of the emission grid (transform `xf`) for the reaction sheet of
// `fuel`: those whose centres lie in a fuel voxel (or tile) near enough to the sheet
// that |φ| < ε is possible there. Throws Error(InputFile) naming `where` at a
// non-finite φ.
openvdb::MaskTree sheet_candidates(const FloatGrid& fuel, const openvdb::math::Transform& xf, double eps,
                                   const std::string& where) {
    const openvdb::math::Transform& fxf = fuel.transform();
    const double h_fuel = fxf.voxelSize()[0];
    const bool aligned = fxf == xf;
    // Non-finite distances: counted (active voxels, a tile for each of its voxels), the
    // first in iteration order named; numerical input, as for temperature and density.
    {
        openvdb::Index64 bad = 0;
        std::optional<Coord> first;
        for (auto it = fuel.cbeginValueOn(); it; ++it)
            if (!std::isfinite(*it)) {
                bad += it.getVoxelCount();
                if (!first) first = it.getBoundingBox().min();
            }
        if (bad > 0)
            throw Error(ErrorKind::Numerical, where + " holds " + std::to_string(bad) + " non-finite value" +
                                                  (bad == 1 ? "" : "s") + " of " +
                                                  std::to_string(fuel.activeVoxelCount()) + " active voxels (first at voxel (" +
                                                  std::to_string(first->x()) + ", " + std::to_string(first->y()) +
                                                  ", " + std::to_string(first->z()) + "))");
    }
    openvdb::MaskTree candidates(false);
    {
        openvdb::tree::ValueAccessor<openvdb::MaskTree> mark(candidates);
        const double reach = eps + 0.8660254 * h_fuel * (aligned ? 0.0 : 1.0);
        for (auto it = fuel.cbeginValueOn(); it; ++it) {
            const float phi = *it;
            const openvdb::CoordBBox box = it.getBoundingBox();
            if (!(std::abs(double(phi)) < reach + (it.isTileValue() ? 0.8660254 * h_fuel * box.dim().x() : 0.0)))
                continue;
            if (aligned) {
                for (auto c = box.begin(); c; ++c) mark.setValueOn(*c);
                continue;
            }
            // The fuel cells' world box in the emission grid's index space.
            openvdb::BBoxd ibox;
            for (int corner = 0; corner < 8; ++corner) {
                const openvdb::Vec3d q(corner & 1 ? box.max().x() + 0.5 : box.min().x() - 0.5,
                                       corner & 2 ? box.max().y() + 0.5 : box.min().y() - 0.5,
                                       corner & 4 ? box.max().z() + 0.5 : box.min().z() - 0.5);
                ibox.expand(xf.worldToIndex(fxf.indexToWorld(q)));
            }
            const Coord lo(int(std::ceil(ibox.min().x())), int(std::ceil(ibox.min().y())), int(std::ceil(ibox.min().z())));
            const Coord hi(int(std::floor(ibox.max().x())), int(std::floor(ibox.max().y())), int(std::floor(ibox.max().z())));
            for (int x = lo.x(); x <= hi.x(); ++x)
                for (int y = lo.y(); y <= hi.y(); ++y)
                    for (int z = lo.z(); z <= hi.z(); ++z) mark.setValueOn(Coord(x, y, z));
        }
    }

    return candidates;
}

SheetEmission sheet_emission(const FloatGrid& fuel, const openvdb::MaskTree& candidates,
                             const openvdb::math::Transform& xf, double eps, double S, const float (&c_rgb)[3],
                             double band_k_max, const std::string& where) {
    const openvdb::math::Transform& fxf = fuel.transform();
    const double h = xf.voxelSize()[0];
    const bool aligned = fxf == xf;
    // φ and its central differences at the emission grid's spacing.
    auto core_tree = std::make_shared<Vec3STree>(candidates, openvdb::Vec3s(0.0f), openvdb::TopologyCopy());
    auto weight_tree = std::make_shared<FloatTree>(candidates, 0.0f, openvdb::TopologyCopy());
    openvdb::tree::LeafManager<Vec3STree> leaves(*core_tree);
    const long n = static_cast<long>(leaves.leafCount());
    long overflow = 0;  // voxels where w, its colour or its band share is not a finite float
    long steep = 0;     // of them, where φ is far from a distance (|∇φ| > 1000, or not finite)
    Coord an_overflow;  // one of them (a steep one where there is one)
    double an_overflow_grad = 0.0;
#pragma omp parallel
    {
        auto facc = fuel.getConstAccessor();
        openvdb::tools::GridSampler<FloatGrid::ConstAccessor, openvdb::tools::BoxSampler> sampler(facc, fxf);
        openvdb::tree::ValueAccessor<FloatTree> wacc(*weight_tree);
        const auto phi_at = [&](const Coord& ijk) -> double {
            if (aligned) return facc.getValue(ijk);
            return sampler.wsSample(xf.indexToWorld(ijk));
        };
#pragma omp for schedule(dynamic, 16) reduction(+ : overflow, steep)
        for (long i = 0; i < n; ++i) {
            Vec3SLeaf& leaf = leaves.leaf(static_cast<size_t>(i));
            FloatLeaf* wleaf = wacc.probeLeaf(leaf.origin());
            for (auto it = leaf.beginValueOn(); it; ++it) {
                const Coord ijk = it.getCoord();
                const double phi = phi_at(ijk);
                const double delta = smoothed_delta_per_m(phi, eps);
                if (delta == 0.0) {
                    it.setValueOff();
                    wleaf->setValueOff(it.pos());
                    continue;
                }
                const double gx = phi_at(ijk.offsetBy(1, 0, 0)) - phi_at(ijk.offsetBy(-1, 0, 0));
                const double gy = phi_at(ijk.offsetBy(0, 1, 0)) - phi_at(ijk.offsetBy(0, -1, 0));
                const double gz = phi_at(ijk.offsetBy(0, 0, 1)) - phi_at(ijk.offsetBy(0, 0, -1));
                const double grad = std::sqrt(gx * gx + gy * gy + gz * gz) / (2.0 * h);
                const float w = static_cast<float>(S * delta * grad);
                const openvdb::Vec3s rgb(w * c_rgb[0], w * c_rgb[1], w * c_rgb[2]);
                if (!std::isfinite(rgb[0]) || !std::isfinite(rgb[1]) || !std::isfinite(rgb[2]) ||
                    !std::isfinite(static_cast<float>(double(w) * band_k_max))) {
                    // A signed distance has |∇φ| = 1: far beyond it, the fuel is to blame.
                    const bool is_steep = !(grad <= 1000.0);
                    const bool first = overflow++ == 0, first_steep = is_steep && steep++ == 0;
                    if (first || first_steep) {
#pragma omp critical(pyre_core_overflow)
                        if (first_steep || an_overflow_grad <= 1000.0) {
                            an_overflow = ijk;
                            an_overflow_grad = grad;
                        }
                    }
                }
                it.setValue(rgb);
                wleaf->setValueOnly(it.pos(), w);
            }
        }
    }
    if (overflow > 0) {
        const std::string at = " voxels (one at voxel (" + std::to_string(an_overflow.x()) + ", " +
                               std::to_string(an_overflow.y()) + ", " + std::to_string(an_overflow.z()) + "))";
        char text[64];
        if (steep > 0) {
            std::snprintf(text, sizeof text, "%.3g", an_overflow_grad);
            throw Error(ErrorKind::Numerical,
                        where + ": the baked emission_core overflows 32-bit floats in " + std::to_string(overflow) + at +
                            ", where the fuel level set is not a signed distance: |grad phi| = " + text +
                            " (about 1 for a level set in metres)");
        }
        std::snprintf(text, sizeof text, "%g", S);
        throw Error(ErrorKind::Numerical, where + ": the baked emission_core overflows 32-bit floats in " +
                                              std::to_string(overflow) + at + ": the sheet radiance " + text +
                                              " W/m^2/sr x the exposure scale is too large");
    }
    openvdb::tools::pruneInactive(*core_tree);
    openvdb::tools::pruneInactive(*weight_tree);
    return {core_tree, weight_tree};
}

// Band grid b += w × `scale` × fractions[b] (the spectrum's share in the band) on the
// sheet's voxels.
void add_sheet_to_bands(const FloatTree& weight, const std::vector<double>& fractions, double scale,
                        std::vector<FloatGrid::Ptr>& bands) {
    // One band per thread (each band its own tree).
    const int nb = static_cast<int>(bands.size());
#pragma omp parallel for schedule(dynamic, 1)
    for (int b = 0; b < nb; ++b) {
        const float k = static_cast<float>(scale * fractions[static_cast<size_t>(b)]);
        if (k == 0.0f) continue;
        openvdb::tree::ValueAccessor<FloatTree> bacc(bands[static_cast<size_t>(b)]->tree());
        for (auto it = weight.cbeginValueOn(); it; ++it) {
            const Coord ijk = it.getCoord();
            bacc.setValue(ijk, bacc.getValue(ijk) + k * *it);
        }
    }
}

}  // namespace pyre::detail
