// Grids on any linear map (rotated, sheared, non-uniformly scaled) read into the
// medium's axis-aligned lattice by pyre's decoder: fields the trilinear interpolant
// reproduces come back exactly, others within the interpolation bound, and renders
// match those of the same field on an axis-aligned grid.
#include "pyre/core/error.hpp"
#include "pyre/medium/grid_medium.hpp"
#include "pyre/openvdb/grid_io.hpp"
#include "pyre/render/render.hpp"
#include "support/scratch_dir.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <string>

using namespace pyre;
namespace fs = std::filesystem;
using openvdb::math::Transform;

namespace {

using Field = std::function<double(const openvdb::Vec3d&)>;

// density = f and emission = (f, f/2, f/4) at every voxel of index box [0, n)³.
std::string write_field(const fs::path& path, const Transform::Ptr& xform, int n, const Field& f) {
    initialize_vdb();
    auto density = openvdb::FloatGrid::create(0.0f);
    density->setName("density");
    density->setTransform(xform);
    auto emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    emission->setName("emission");
    emission->setTransform(xform->copy());
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            for (int k = 0; k < n; ++k) {
                const openvdb::Coord c(i, j, k);
                const float v = float(f(xform->indexToWorld(c)));
                density->tree().setValue(c, v);
                emission->tree().setValue(c, openvdb::Vec3s(v, 0.5f * v, 0.25f * v));
            }
    write_vdb_atomic(path.string(), {density, emission}, openvdb::MetaMap());
    return path.string();
}

Transform::Ptr rotated_map() {
    auto t = Transform::createLinearTransform(0.05);
    t->preRotate(0.52, openvdb::math::Y_AXIS);
    t->preRotate(0.35, openvdb::math::X_AXIS);
    t->postTranslate(openvdb::Vec3d(0.3, -0.2, 0.1));
    return t;
}

Transform::Ptr sheared_map() {
    // Columns (0.05, 0, 0), (0.02, 0.06, 0), (0, 0.01, 0.04): sheared, non-uniform.
    openvdb::Mat4d m(0.05, 0.0, 0.0, 0.0,  //
                     0.02, 0.06, 0.0, 0.0,  //
                     0.0, 0.01, 0.04, 0.0,  //
                     -0.1, 0.2, 0.05, 1.0);
    return Transform::Ptr(new Transform(openvdb::math::MapBase::Ptr(new openvdb::math::AffineMap(m))));
}

Transform::Ptr non_uniform_map() {
    return Transform::Ptr(new Transform(openvdb::math::MapBase::Ptr(
        new openvdb::math::ScaleTranslateMap(openvdb::Vec3d(0.04, 0.06, 0.05), openvdb::Vec3d(0.0, 0.1, -0.2)))));
}

// Each lattice voxel whose centre lies where the grid's trilinear stencil is inside
// its [0, n)³ box: check(σa there, f at the centre).
int for_interior_voxels(const GridMedium& m, const Transform& xform, int n,
                        const std::function<void(double got, const openvdb::Vec3d& centre)>& check) {
    const DenseLattice& L = m.lattice();
    int checked = 0;
    for (int z = 0; z < L.nz; ++z)
        for (int y = 0; y < L.ny; ++y)
            for (int x = 0; x < L.nx; ++x) {
                const openvdb::Vec3d w(L.world_origin.x + x * L.voxel_size_m, L.world_origin.y + y * L.voxel_size_m,
                                       L.world_origin.z + z * L.voxel_size_m);
                const openvdb::Vec3d q = xform.worldToIndex(w);
                if (q.x() < 0.0 || q.y() < 0.0 || q.z() < 0.0 || q.x() >= n - 1 || q.y() >= n - 1 || q.z() >= n - 1)
                    continue;
                const std::size_t v = (std::size_t(z) * std::size_t(L.ny) + std::size_t(y)) * std::size_t(L.nx) +
                                      std::size_t(x);
                check(double(L.data[v * std::size_t(L.channel_count)]), w);
                ++checked;
            }
    return checked;
}

double smallest_edge_m(const Transform& xform) {
    const openvdb::Vec3d o = xform.indexToWorld(openvdb::Vec3d(0.0));
    double h = HUGE_VAL;
    for (int a = 0; a < 3; ++a) {
        openvdb::Vec3d e(0.0);
        e[a] = 1.0;
        h = std::min(h, (xform.indexToWorld(e) - o).length());
    }
    return h;
}

}  // namespace

TEST_CASE("rotated, sheared and non-uniform maps: a linear field comes back exactly on the lattice",
          "[render][medium]") {
    const fs::path dir = test::scratch_dir("transforms_linear");
    // Trilinear interpolation reproduces any affine function of the index, hence of the
    // world position: the lattice must hold f at its centres up to float rounding.
    const Field f = [](const openvdb::Vec3d& w) { return 3.0 + 0.5 * w.x() - 0.3 * w.y() + 0.8 * w.z(); };
    const int n = 20;
    const std::pair<const char*, Transform::Ptr> maps[] = {
        {"rotated", rotated_map()}, {"sheared", sheared_map()}, {"non_uniform", non_uniform_map()}};
    for (const auto& [name, xform] : maps) {
        INFO(name);
        const std::string path = write_field(dir / (std::string(name) + ".vdb"), xform, n, f);
        const GridMedium m = GridMedium::load(path, MediumOptions{});
        CHECK(m.voxel_size_m() == Approx(smallest_edge_m(*xform)).epsilon(1e-12));
        double worst = 0.0;
        const int checked = for_interior_voxels(m, *xform, n, [&](double got, const openvdb::Vec3d& w) {
            worst = std::max(worst, std::abs(got - f(w)) / f(w));
        });
        CHECK(checked > 2000);
        CHECK(worst < 1e-5);
        // The medium's box holds the grid's whole world box (its corners ± half a voxel).
        const Box& b = m.bounds();
        for (int corner = 0; corner < 8; ++corner) {
            const openvdb::Vec3d q((corner & 1) ? n - 1.0 : 0.0, (corner & 2) ? n - 1.0 : 0.0,
                                   (corner & 4) ? n - 1.0 : 0.0);
            const openvdb::Vec3d w = xform->indexToWorld(q);
            CHECK(w.x() >= b.lo.x - 1e-9);
            CHECK(w.x() <= b.hi.x + 1e-9);
            CHECK(w.y() >= b.lo.y - 1e-9);
            CHECK(w.y() <= b.hi.y + 1e-9);
            CHECK(w.z() >= b.lo.z - 1e-9);
            CHECK(w.z() <= b.hi.z + 1e-9);
        }
    }
}

TEST_CASE("rotated maps: a quadratic field stays within the trilinear interpolation bound", "[render][medium]") {
    const fs::path dir = test::scratch_dir("transforms_quadratic");
    // f = 1 + κ|w − c|²: along index axis a its second derivative is 2κ·e_a² (e_a the
    // voxel edge), so trilinear interpolation errs by at most Σ_a κ·e_a²/4.
    const openvdb::Vec3d c(0.35, 0.25, 0.55);
    const double kappa = 4.0;
    const Field f = [&](const openvdb::Vec3d& w) { return 1.0 + kappa * (w - c).lengthSqr(); };
    const int n = 20;
    for (const auto& xform : {rotated_map(), sheared_map()}) {
        const std::string path = write_field(dir / "quadratic.vdb", xform, n, f);
        const GridMedium m = GridMedium::load(path, MediumOptions{});
        double bound = 0.0;
        const openvdb::Vec3d o = xform->indexToWorld(openvdb::Vec3d(0.0));
        for (int a = 0; a < 3; ++a) {
            openvdb::Vec3d e(0.0);
            e[a] = 1.0;
            bound += kappa * (xform->indexToWorld(e) - o).lengthSqr() / 4.0;
        }
        double worst = 0.0, largest = 0.0;
        const int checked = for_interior_voxels(m, *xform, n, [&](double got, const openvdb::Vec3d& w) {
            worst = std::max(worst, std::abs(got - f(w)));
            largest = std::max(largest, f(w));
        });
        INFO("worst " << worst << ", bound " << bound);
        CHECK(checked > 2000);
        CHECK(worst <= bound + 1e-6 * largest);
        CHECK(worst > 0.05 * bound);  // the samples fall between the grid's voxels
    }
}

TEST_CASE("a rotated grid renders as the same field on an axis-aligned grid", "[render][medium]") {
    const fs::path dir = test::scratch_dir("transforms_render");
    // A smooth blob, well inside both grids.
    const openvdb::Vec3d c(0.3, -0.0, 0.45);
    const Field f = [&](const openvdb::Vec3d& w) { return 6.0 * std::exp(-(w - c).lengthSqr() / (2 * 0.12 * 0.12)); };
    const int n = 36;
    auto rotated = Transform::createLinearTransform(0.025);
    rotated->preRotate(0.6, openvdb::math::Z_AXIS);
    rotated->preRotate(0.4, openvdb::math::X_AXIS);
    rotated->postTranslate(c - rotated->indexToWorld(openvdb::Vec3d(n / 2.0)));
    auto aligned = Transform::createLinearTransform(0.025);
    aligned->postTranslate(c - aligned->indexToWorld(openvdb::Vec3d(n / 2.0)));
    const GridMedium a = GridMedium::load(write_field(dir / "rotated.vdb", rotated, n, f), MediumOptions{});
    const GridMedium b = GridMedium::load(write_field(dir / "aligned.vdb", aligned, n, f), MediumOptions{});
    const Camera camera(Vec3(c.x() + 0.2, c.y() + 0.3, c.z() + 1.4), Vec3(c.x(), c.y(), c.z()), Vec3(0, 1, 0), 30.0,
                        64, 64);
    const Image ia = render(a, camera, RenderSettings{});
    const Image ib = render(b, camera, RenderSettings{});
    double sum_a = 0.0, sum_b = 0.0, worst = 0.0, peak = 0.0;
    for (std::size_t k = 0; k < ia.pixels.size(); ++k) {
        sum_a += ia.pixels[k];
        sum_b += ib.pixels[k];
        worst = std::max(worst, double(std::abs(ia.pixels[k] - ib.pixels[k])));
        peak = std::max(peak, double(ib.pixels[k]));
    }
    INFO("sums " << sum_a << " " << sum_b << ", worst " << worst << " of " << peak);
    REQUIRE(peak > 0.0);
    // Measured: sums within 0.21 %, the worst pixel 0.42 % of the peak (64 × 64, 2.5 cm
    // voxels, a blob of σ = 12 cm; the resampled lattice's own interpolation error).
    CHECK(sum_a == Approx(sum_b).epsilon(0.005));
    CHECK(worst <= 0.01 * peak);
}

TEST_CASE("frustum maps are refused naming the grid", "[render][medium]") {
    const fs::path dir = test::scratch_dir("transforms_frustum");
    const auto frustum =
        Transform::createFrustumTransform(openvdb::BBoxd(openvdb::Vec3d(0.0), openvdb::Vec3d(9.0)), 0.5, 2.0, 0.1);
    const std::string path = write_field(dir / "frustum.vdb", frustum, 8, [](const openvdb::Vec3d&) { return 1.0; });
    CHECK_THROWS_WITH(GridMedium::load(path, MediumOptions{}, &read_medium_openvdb),
                      Catch::Contains(path) && Catch::Contains("grid 'emission'") && Catch::Contains("frustum"));
}
