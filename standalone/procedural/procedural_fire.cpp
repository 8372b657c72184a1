#include "procedural/procedural_fire.hpp"

#include "pyre/core/constants.hpp"
#include "pyre/openvdb/grid_io.hpp"
#include "pyre/core/version.hpp"

#include <openvdb/tools/Dense.h>

#include <algorithm>
#include <cmath>

namespace pyre {

namespace {
constexpr double ambient_K = 300.0;
constexpr double peak_K = 1950.0;   // the flame's hottest region
constexpr double tip_K = 850.0;     // at the top of the box
constexpr double burner_radius_m = 0.16;

double smoothstep(double a, double b, double x) {
    const double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}
}  // namespace

ProceduralFire make_procedural_fire(int cells_across) {
    initialize_vdb();
    const int nx = cells_across, ny = 2 * cells_across, nz = cells_across;
    const double dx = 1.0 / cells_across;
    const openvdb::CoordBBox box(openvdb::Coord(0), openvdb::Coord(nx - 1, ny - 1, nz - 1));
    openvdb::tools::Dense<float, openvdb::tools::LayoutZYX> T(box, static_cast<float>(ambient_K)), rho(box, 0.0f);
    const double two_pi = 2.0 * constants::pi;
#pragma omp parallel for schedule(static)
    for (int i = 0; i < nx; ++i)
        for (int j = 0; j < ny; ++j)
            for (int k = 0; k < nz; ++k) {
                // Voxel centre in metres, origin at the burner's centre on the floor.
                const double x = (i + 0.5) * dx - 0.5, y = (j + 0.5) * dx, z = (k + 0.5) * dx - 0.5;
                const double theta = std::atan2(z, x);
                // Tongues: the radius wobbles with height and angle; the flame leans and
                // sways a little with height.
                const double sway = 0.04 * std::sin(two_pi * 0.9 * y) * smoothstep(0.2, 1.5, y);
                const double r = std::hypot(x - sway, z);
                const double wobble = 1.0 + 0.22 * std::sin(3.0 * theta + 9.0 * y) +
                                      0.12 * std::sin(5.0 * theta - 14.0 * y + 1.3) +
                                      0.08 * std::sin(23.0 * y + 2.0 * theta);
                // Width: flares above the burner, then necks into a tip.
                const double width = burner_radius_m * (1.0 + 0.9 * smoothstep(0.0, 0.35, y)) *
                                     (1.0 - 0.75 * smoothstep(0.6, 1.9, y));
                const double q = r * wobble / std::max(width, 1e-3);
                // Centreline temperature: hot core above the burner, cooling towards the top.
                const double rise = smoothstep(0.0, 0.25, y);
                const double Tc = ambient_K + rise * (peak_K - ambient_K) * std::exp(-std::pow(std::max(y - 0.45, 0.0) / 1.1, 2.0)) +
                                  (tip_K - ambient_K) * smoothstep(1.0, 2.0, y) * 0.3;
                const double Tv = ambient_K + (Tc - ambient_K) * std::exp(-q * q);
                // Soot forms above the blue core and thins out upwards.
                const double soot = smoothstep(0.08, 0.5, y) * (1.0 - 0.6 * smoothstep(1.2, 2.0, y)) *
                                    std::exp(-0.7 * q * q);
                const bool inside = Tv > 400.0 || soot > 1e-3;
                T.setValue(i, j, k, static_cast<float>(inside ? Tv : ambient_K));
                rho.setValue(i, j, k, inside ? static_cast<float>(0.8 * soot) : 0.0f);
            }
    ProceduralFire fire;
    fire.temperature = openvdb::FloatGrid::create(static_cast<float>(ambient_K));
    fire.density = openvdb::FloatGrid::create(0.0f);
    openvdb::tools::copyFromDense(T, fire.temperature->tree(), 0.0f);
    openvdb::tools::copyFromDense(rho, fire.density->tree(), 0.0f);
    // Index (i, j, k) has its centre at (i + ½) dx from the box corner (docs/scenes.md).
    auto xform = openvdb::math::Transform::createLinearTransform(dx);
    xform->postTranslate(openvdb::Vec3d(-0.5 + 0.5 * dx, 0.5 * dx, -0.5 + 0.5 * dx));
    for (auto& g : {fire.temperature, fire.density}) g->setTransform(xform->copy());
    fire.temperature->setName("temperature");
    fire.density->setName("density");
    fire.density->setGridClass(openvdb::GRID_FOG_VOLUME);
    fire.temperature->insertMeta("pyre:units", openvdb::StringMetadata("K"));
    fire.metadata.insertMeta("pyre:sigma_a_per_density", openvdb::DoubleMetadata(fire.sigma_a_per_density_per_m));
    fire.metadata.insertMeta("pyre:source", openvdb::StringMetadata("procedural fire (builtin:fire)"));
    fire.metadata.insertMeta("pyre:units", openvdb::StringMetadata("metres, kelvin, y up"));
    fire.metadata.insertMeta("pyre:version", openvdb::StringMetadata(version_string()));
    return fire;
}

}  // namespace pyre
