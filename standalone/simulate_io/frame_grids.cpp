#include "simulate_io/frame_grids.hpp"

#include <openvdb/tools/SignedFloodFill.h>

#include <cmath>
#include <string>
#include <vector>

namespace pyre {

namespace {

openvdb::math::Transform::Ptr centred_transform(const sim::Vec3d& origin_m, double h_m) {
    // Voxel centres at (index + 1/2) h from the domain origin.
    openvdb::math::Transform::Ptr xf = openvdb::math::Transform::createLinearTransform(h_m);
    xf->postTranslate(openvdb::Vec3d(origin_m[0] + 0.5 * h_m, origin_m[1] + 0.5 * h_m, origin_m[2] + 0.5 * h_m));
    return xf;
}

// A sparse float grid of `values` on `dims`: voxels active where keep(value).
template <typename Keep>
openvdb::FloatGrid::Ptr sparse_grid(const std::string& name, sim::Dims dims, const std::vector<float>& values,
                                    float background, Keep keep, openvdb::math::Transform::Ptr xf) {
    openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(background);
    grid->setName(name);
    grid->setTransform(xf);
    openvdb::FloatGrid::Accessor acc = grid->getAccessor();
    std::size_t n = 0;
    for (int k = 0; k < dims.nz; ++k)
        for (int j = 0; j < dims.ny; ++j)
            for (int i = 0; i < dims.nx; ++i, ++n)
                if (keep(values[n])) acc.setValue(openvdb::Coord(i, j, k), values[n]);
    return grid;
}

}  // namespace

openvdb::GridPtrVec frame_grids(const sim::FrameOutput& frame) {
    openvdb::initialize();
    const auto xf_scalar = centred_transform(frame.origin_m, frame.scalar_h_m);
    const auto xf_vel = centred_transform(frame.origin_m, frame.velocity_h_m);

    constexpr float kDensityFloor = 1e-4f;  // 1/m: below this a voxel is left inactive
    auto g_density = sparse_grid("density", frame.scalar_cells, frame.sigma_a_per_m, 0.0f,
                                 [](float v) { return v > kDensityFloor; }, xf_scalar);
    g_density->setGridClass(openvdb::GRID_FOG_VOLUME);
    g_density->insertMeta("pyre:sigma_a_per_density", openvdb::FloatMetadata(float(sim::kSigmaAPerDensityPerM)));
    const float T_air = float(frame.T_air_K);
    auto g_T = sparse_grid("temperature", frame.scalar_cells, frame.T_K, T_air,
                           [T_air](float v) { return v > T_air + 1.0f; }, xf_scalar);
    auto g_flame = sparse_grid("flame", frame.scalar_cells, frame.flame, 0.0f, [](float v) { return v > 0.0f; },
                               xf_scalar);

    // fuel = -phi (OpenVDB's sign: negative inside the blue core), narrow band.
    std::vector<float> fuel(frame.phi_m.size());
    for (std::size_t n = 0; n < fuel.size(); ++n) fuel[n] = -frame.phi_m[n];
    const float band = float(frame.band_m);
    auto g_fuel = sparse_grid("fuel", frame.velocity_cells, fuel, band, [band](float v) { return std::fabs(v) < band; },
                              xf_vel);
    g_fuel->setGridClass(openvdb::GRID_LEVEL_SET);
    openvdb::tools::signedFloodFill(g_fuel->tree());  // inactive inside: -band

    openvdb::Vec3SGrid::Ptr g_vel = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    g_vel->setName("vel");
    g_vel->setTransform(xf_vel);
    g_vel->setVectorType(openvdb::VEC_CONTRAVARIANT_RELATIVE);
    {
        auto acc = g_vel->getAccessor();
        constexpr float kSpeedFloor = 1e-4f;  // m/s
        const sim::Dims d = frame.velocity_cells;
        std::size_t n = 0;
        for (int k = 0; k < d.nz; ++k)
            for (int j = 0; j < d.ny; ++j)
                for (int i = 0; i < d.nx; ++i, ++n) {
                    const sim::Vec3f& v = frame.velocity_m_per_s[n];
                    if (std::fabs(v[0]) + std::fabs(v[1]) + std::fabs(v[2]) > kSpeedFloor)
                        acc.setValue(openvdb::Coord(i, j, k), openvdb::Vec3s(v[0], v[1], v[2]));
                }
    }
    openvdb::GridPtrVec grids;
    grids.push_back(g_density);
    grids.push_back(g_T);
    grids.push_back(g_fuel);
    grids.push_back(g_flame);
    grids.push_back(g_vel);
    return grids;
}

}  // namespace pyre
