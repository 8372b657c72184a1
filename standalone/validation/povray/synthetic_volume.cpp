#include "validation/povray/synthetic_volume.hpp"

#include "pyre/core/constants.hpp"
#include "pyre/core/error.hpp"
#include "pyre/core/invalid_parameter.hpp"

#include <algorithm>
#include <cmath>

namespace pyre::povray {

namespace {

// A uniform value in [0, 1) per (voxel, stream): a 32-bit integer hash (lowbias32).
float hash01(std::uint32_t seed, int i, int j, int k, std::uint32_t stream) {
    std::uint32_t h = seed * 0x9E3779B9u ^ std::uint32_t(i) * 0x85EBCA6Bu ^
                      std::uint32_t(j) * 0xC2B2AE35u ^ std::uint32_t(k) * 0x27D4EB2Fu ^
                      stream * 0x165667B1u;
    h ^= h >> 16;
    h *= 0x7feb352du;
    h ^= h >> 15;
    h *= 0x846ca68bu;
    h ^= h >> 16;
    return float(h >> 8) * (1.0f / 16777216.0f);
}

double smoothstep(double e0, double e1, double x) {
    const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

struct Sample {
    openvdb::Vec3s Le;  // radiance per metre
    float density;
};

// Smooth plume, x, z in [−½, ½], y in [0, 1] (metres).
Sample smooth_fire(double x, double y, double z) {
    const double two_pi = 2.0 * constants::pi;
    const double xw = x - 0.04 * std::sin(two_pi * 1.5 * y);  // a gentle lean
    const double rho2 = xw * xw + z * z;
    const double s = 0.12 + 0.05 * y;
    const double theta = std::exp(-rho2 / (2.0 * s * s)) * std::exp(-std::pow((y - 0.35) / 0.25, 2));
    const double soot_s = s + 0.05;
    const double soot = std::exp(-rho2 / (2.0 * soot_s * soot_s)) * std::exp(-std::pow((y - 0.68) / 0.2, 2));
    Sample out;
    const double scale = 6.0;  // peak radiance per metre of the core's red channel
    out.Le = openvdb::Vec3s(float(scale * std::pow(theta, 1.5)), float(scale * 0.45 * std::pow(theta, 2.5)),
                            float(scale * 0.12 * std::pow(theta, 4.0)));
    out.density = float(soot + 0.25 * theta);
    return out;
}

// Value noise in [0, 1): hash values on a lattice of `cell` voxels, trilinear between.
double value_noise(std::uint32_t seed, std::uint32_t stream, double x, double y, double z, double cell) {
    const double u = x / cell, v = y / cell, w = z / cell;
    const int i = int(std::floor(u)), j = int(std::floor(v)), k = int(std::floor(w));
    const double fu = u - i, fv = v - j, fw = w - k;
    double sum = 0.0;
    for (int c = 0; c < 8; ++c) {
        const int di = c & 1, dj = (c >> 1) & 1, dk = (c >> 2) & 1;
        const double weight = (di ? fu : 1 - fu) * (dj ? fv : 1 - fv) * (dk ? fw : 1 - fw);
        sum += weight * double(hash01(seed, i + di, j + dj, k + dk, stream));
    }
    return sum;
}

}  // namespace

VdbFile make_synthetic_volume(const SyntheticSpec& spec) {
    if (spec.size < 2 || spec.size > 1024)
        throw InvalidParameter("SyntheticSpec::size",
                               std::to_string(spec.size) + ": validation volumes have 2..1024 voxels per axis");
    initialize_vdb();
    const int n = spec.size;
    const double dx = 1.0 / n;
    const openvdb::Vec3d origin(-0.5, 0.0, -0.5);  // the domain's low corner (metres)
    auto xf = openvdb::math::Transform::createLinearTransform(dx);
    xf->postTranslate(origin + openvdb::Vec3d(0.5 * dx));  // voxel centres at (index + ½)·dx

    auto emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    auto density = openvdb::FloatGrid::create(0.0f);
    emission->setName("emission");
    density->setName("density");
    emission->setTransform(xf);
    density->setTransform(xf->copy());
    emission->setGridClass(openvdb::GRID_UNKNOWN);
    emission->setVectorType(openvdb::VEC_INVARIANT);
    density->setGridClass(openvdb::GRID_FOG_VOLUME);

    auto ea = emission->getAccessor();
    auto da = density->getAccessor();
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const openvdb::Coord c(i, j, k);
                const openvdb::Vec3d p = xf->indexToWorld(c);
                Sample s{openvdb::Vec3s(0.0f), 0.0f};
                switch (spec.kind) {
                    case SyntheticKind::SmoothFire: s = smooth_fire(p.x(), p.y(), p.z()); break;
                    case SyntheticKind::TurbulentFire: {
                        s = smooth_fire(p.x(), p.y(), p.z());
                        // Detail at 8 and 3 voxels, as a simulation's eddies and flame sheets.
                        const double noise = 0.6 * value_noise(spec.seed, 0, i, j, k, 8.0) +
                                             0.4 * value_noise(spec.seed, 1, i, j, k, 3.0);
                        const float m = float(0.25 + 1.5 * noise);
                        const float md = float(0.25 + 1.5 * value_noise(spec.seed, 2, i, j, k, 5.0));
                        s.Le *= m;
                        s.density *= md;
                        break;
                    }
                    case SyntheticKind::Constant:
                        s = {openvdb::Vec3s(1.0f, 0.5f, 0.25f), 1.0f};
                        break;
                    case SyntheticKind::VoxelNoise: {
                        // Unit ball-ish window of radius 0.45 m around the cube's centre.
                        const double r = (p - openvdb::Vec3d(0.0, 0.5, 0.0)).length();
                        const float w = float(1.0 - smoothstep(0.35, 0.45, r));
                        s.Le = openvdb::Vec3s(3.0f * w * hash01(spec.seed, i, j, k, 0),
                                              1.5f * w * hash01(spec.seed, i, j, k, 1),
                                              0.75f * w * hash01(spec.seed, i, j, k, 2));
                        s.density = w * hash01(spec.seed, i, j, k, 3);
                        break;
                    }
                }
                // Every voxel of the cube is active: the medium's box is the whole cube.
                ea.setValue(c, s.Le);
                da.setValue(c, s.density);
            }

    VdbFile file;
    file.path = name_of(kSyntheticKindNames, spec.kind);
    file.grids = {emission, density};
    file.metadata = std::make_shared<openvdb::MetaMap>();
    file.metadata->insertMeta("pyre:sigma_a_per_density", openvdb::DoubleMetadata(spec.sigma_a_per_density));
    file.metadata->insertMeta("pyre:units", openvdb::StringMetadata("metres; emission per metre"));
    file.metadata->insertMeta("pyre:validation_scene", openvdb::StringMetadata(name_of(kSyntheticKindNames, spec.kind)));
    return file;
}

}  // namespace pyre::povray
