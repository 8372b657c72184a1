// The sparse layout of the medium against the dense one: the same samples bit for bit
// everywhere (inside bricks, across brick and node boundaries, in the outer half voxel
// and outside the box), the same value ranges, extents that hold every non-zero sample,
// and memory that follows the stored bricks.
#include "pyre/medium/grid_medium.hpp"
#include "pyre/openvdb/grid_io.hpp"
#include "pyre/render/marcher.hpp"
#include "medium/sparse_lattice.hpp"
#include "support/render_fixtures.hpp"
#include "support/scratch_dir.hpp"

#include <catch2/catch.hpp>

#include <openvdb/openvdb.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

using namespace pyre;

namespace {

// A lattice of nx × ny × nz voxels, 4 channels, holding balls {x, y, z, r} (voxels) of
// smooth values and zero elsewhere.
DenseLattice blob_lattice(int nx, int ny, int nz, const std::vector<std::array<double, 4>>& blobs, double h = 0.01,
                          Vec3 origin = Vec3(0.3, -0.2, 0.1)) {
    return test::make_lattice(nx, ny, nz, h, origin, [&](int x, int y, int z) {
        test::Voxel v{0.0f, 0.0f, 0.0f, 0.0f};
        for (const auto& b : blobs) {
            const double r2 = (x - b[0]) * (x - b[0]) + (y - b[1]) * (y - b[1]) + (z - b[2]) * (z - b[2]);
            if (r2 > b[3] * b[3]) continue;
            const double w = 1.0 - r2 / (b[3] * b[3]);
            v.sigma_a += float(40.0 * w);
            v.r += float(3.0 * w * w);
            v.g += float(2.0 * w);
            v.b += float(0.5 + 0.5 * std::sin(0.3 * x + 0.2 * y));
        }
        return v;
    });
}

std::vector<std::string> rgb_names() { return {"sigma_a", "emission.r", "emission.g", "emission.b"}; }

bool same_bits(const float* a, const float* b, int n) { return std::memcmp(a, b, sizeof(float) * std::size_t(n)) == 0; }

}  // namespace

TEST_CASE("a sparse medium samples the dense one's bits everywhere", "[medium][sparse]") {
    // Two blobs far apart in a box that is not a multiple of the brick size, one on a
    // node boundary (voxel 128).
    const DenseLattice L = blob_lattice(141, 37, 29, {{20, 18, 14, 9}, {127.5, 10, 20, 7}});
    const GridMedium dense = GridMedium::from_lattice(L, rgb_names());
    const GridMedium sparse = GridMedium::from_lattice(L, rgb_names(), "", MediumLayout::Sparse);
    REQUIRE(sparse.layout() == MediumLayout::Sparse);
    REQUIRE(dense.layout() == MediumLayout::Dense);
    CHECK(sparse.bounds().lo.x == dense.bounds().lo.x);
    CHECK(sparse.bounds().hi.z == dense.bounds().hi.z);

    std::mt19937 rng(3);
    const Box& b = dense.bounds();
    std::uniform_real_distribution<double> ux(b.lo.x - 0.02, b.hi.x + 0.02), uy(b.lo.y - 0.02, b.hi.y + 0.02),
        uz(b.lo.z - 0.02, b.hi.z + 0.02);
    float a[4], c[4];
    int nonzero = 0;
    for (int i = 0; i < 200000; ++i) {
        const Vec3 p(ux(rng), uy(rng), uz(rng));
        dense.sample(p, a);
        sparse.sample(p, c);
        if (!same_bits(a, c, 4)) {
            INFO("at " << p.x << " " << p.y << " " << p.z << ": " << a[0] << " vs " << c[0]);
            REQUIRE(same_bits(a, c, 4));
        }
        nonzero += a[0] != 0.0f;
    }
    CHECK(nonzero > 1000);
    // On the brick and node boundaries exactly (lattice voxel x + align multiple of 8).
    for (int x = 0; x <= 141; ++x)
        for (const double f : {0.0, 0.5, 0.999}) {
            const Vec3 p = L.world_origin + Vec3(x - 0.5 + f, 10.0, 20.0) * L.voxel_size_m;
            dense.sample(p, a);
            sparse.sample(p, c);
            REQUIRE(same_bits(a, c, 4));
        }
}

TEST_CASE("a sparse medium's value ranges and ray extents agree with the dense one", "[medium][sparse]") {
    // Blobs inside and on the box's faces (its outer half voxel holds the face's values).
    const DenseLattice L = blob_lattice(90, 70, 60, {{30, 30, 30, 12}, {75, 50, 40, 6}, {0, 35, 0, 10}, {89, 69, 59, 8}});
    const GridMedium dense = GridMedium::from_lattice(L, rgb_names());
    const GridMedium sparse = GridMedium::from_lattice(L, rgb_names(), "", MediumLayout::Sparse);
    std::mt19937 rng(5);
    const Box& b = dense.bounds();
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < 300; ++i) {
        Vec3 lo(b.lo.x + u(rng) * (b.hi.x - b.lo.x), b.lo.y + u(rng) * (b.hi.y - b.lo.y),
                b.lo.z + u(rng) * (b.hi.z - b.lo.z));
        const Vec3 hi = lo + Vec3(u(rng), u(rng), u(rng)) * 0.2;
        for (int ch = 0; ch < 4; ++ch) {
            float d0, d1, s0, s1;
            dense.value_range(ch, lo, hi, &d0, &d1);
            sparse.value_range(ch, lo, hi, &s0, &s1);
            REQUIRE(d0 == s0);
            REQUIRE(d1 == s1);
        }
    }
    // Every non-zero sample along a ray lies in one of the sparse extents, under its majorant.
    std::vector<RayExtent> extents;
    float v[4];
    for (int i = 0; i < 2000; ++i) {
        // From outside, through every face, and some grazing the faces' outer half voxel.
        const Vec3 o(b.lo.x - 0.1, b.lo.y + u(rng) * (b.hi.y - b.lo.y), b.lo.z + u(rng) * (b.hi.z - b.lo.z));
        Vec3 d(1.0, u(rng) - 0.5, u(rng) - 0.5);
        if (i % 4 == 1) d.y *= 0.02;
        if (i % 4 == 2) d = -d;
        d = d * (1.0 / std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z));
        const Ray ray{i % 4 == 2 ? Vec3(b.hi.x + 0.1, o.y, o.z) : o, d};
        sparse.ray_extents(ray, 0.0, 10.0, extents);
        int in_extents = 0;
        for (double t = 0.0; t < 2.0; t += 0.0007) {
            sparse.sample(ray.at(t), v);
            if (v[0] == 0.0f && v[1] == 0.0f && v[2] == 0.0f && v[3] == 0.0f) continue;
            bool inside = false;
            for (const RayExtent& e : extents)
                if (t >= e.t0 - 1e-9 && t <= e.t1 + 1e-9) inside = inside || v[0] <= e.max_sigma_a;
            INFO("ray " << i << " t " << t << " sigma_a " << v[0]);
            REQUIRE(inside);
            ++in_extents;
        }
        (void)in_extents;
    }
}

TEST_CASE("the march gives the same image from either layout", "[medium][sparse][render]") {
    const DenseLattice L = blob_lattice(100, 80, 70, {{30, 30, 30, 14}, {80, 60, 45, 9}, {0, 0, 35, 12}, {99, 40, 69, 9}});
    const GridMedium dense = GridMedium::from_lattice(L, rgb_names());
    const GridMedium sparse = GridMedium::from_lattice(L, rgb_names(), "", MediumLayout::Sparse);
    MarchSettings s;
    s.step_m = dense.auto_step_m();
    const Marcher md(dense, s), ms(sparse, s);
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const Box& b = dense.bounds();
    float a[3], c[3];
    double sum = 0.0;
    for (int i = 0; i < 5000; ++i) {
        const Vec3 target(b.lo.x + u(rng) * (b.hi.x - b.lo.x), b.lo.y + u(rng) * (b.hi.y - b.lo.y),
                          b.lo.z + u(rng) * (b.hi.z - b.lo.z));
        const Vec3 o(b.centre().x + 0.3, b.centre().y + 0.2, b.hi.z + 1.0);
        Vec3 d = target - o;
        d = d * (1.0 / std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z));
        const double jitter = 0.05 + 0.95 * u(rng);
        const MarchResult rd = md.integrate({o, d}, 0.0, 100.0, a, jitter);
        const MarchResult rs = ms.integrate({o, d}, 0.0, 100.0, c, jitter);
        REQUIRE(same_bits(a, c, 3));
        REQUIRE(rd.transmittance == rs.transmittance);
        sum += double(a[0]);
    }
    CHECK(sum > 0.0);
}


namespace {

// A ball of radius r voxels centred on index c: density 1 + smooth variation inside,
// emission RGB and a temperature; background 0 (temperature 300 K, as pyre writes it).
struct Ball {
    openvdb::Coord c;
    int r;
};
// With `tiles`: also a constant tile one level above the leaves (16³ at (64, 0, 0)) in
// density and emission, and an inactive leaf value inside the first ball (the samplers
// read inactive values too).
std::string write_balls(const std::string& dir, const std::string& name, const std::vector<Ball>& balls,
                        double h = 0.01, bool tiles = false) {
    auto density = openvdb::FloatGrid::create(0.0f);
    density->setName("density");
    auto temperature = openvdb::FloatGrid::create(300.0f);
    temperature->setName("temperature");
    auto emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    emission->setName("emission");
    const auto xf = openvdb::math::Transform::createLinearTransform(h);
    for (openvdb::GridBase* g : std::initializer_list<openvdb::GridBase*>{density.get(), temperature.get(), emission.get()})
        g->setTransform(xf->copy());
    auto d = density->getAccessor();
    auto t = temperature->getAccessor();
    auto e = emission->getAccessor();
    for (const Ball& b : balls)
        for (int z = -b.r; z <= b.r; ++z)
            for (int y = -b.r; y <= b.r; ++y)
                for (int x = -b.r; x <= b.r; ++x) {
                    const double w = 1.0 - double(x * x + y * y + z * z) / double(b.r * b.r);
                    if (w <= 0.0) continue;
                    const openvdb::Coord p = b.c.offsetBy(x, y, z);
                    d.setValue(p, float(20.0 * w + 0.5 + 0.5 * std::sin(0.4 * x)));
                    t.setValue(p, float(900.0 + 1100.0 * w));
                    e.setValue(p, openvdb::Vec3s(float(4.0 * w * w), float(2.0 * w), float(0.3 + 0.2 * std::cos(0.3 * y))));
                }
    if (tiles) {
        const openvdb::CoordBBox tile(openvdb::Coord(64, 0, 0), openvdb::Coord(79, 15, 15));
        density->tree().fill(tile, 0.75f);
        emission->tree().fill(tile, openvdb::Vec3s(0.125f, 0.25f, 0.5f));
        temperature->tree().fill(tile, 1200.0f);
        d.setValueOff(balls.front().c.offsetBy(1, 2, 0), 7.0f);
    }
    const std::string path = dir + "/" + name + ".vdb";
    write_vdb_atomic(path, {density, temperature, emission}, openvdb::MetaMap());
    return path;
}

MediumOptions with_layout(MediumLayout layout, MediumMode mode = MediumMode::Rgb) {
    MediumOptions o;
    o.layout = layout;
    o.mode = mode;
    return o;
}

}  // namespace

TEST_CASE("a file read into either layout holds the same voxels and samples", "[medium][sparse]") {
    initialize_vdb();
    const std::string dir = test::scratch_dir("sparse_same").string();
    // Balls across leaf, brick-block (64) and node (128) boundaries, at negative indices;
    // then the same with a tile and an inactive value.
    const std::string plain = write_balls(dir, "balls", {{{-70, 3, -9}, 11}, {{60, 40, 120}, 9}, {{127, -64, 5}, 6}});
    const std::string tiled =
        write_balls(dir, "tiled", {{{-70, 3, -9}, 11}, {{60, 40, 120}, 9}, {{127, -64, 5}, 6}}, 0.01, true);
    for (const std::string& path : {plain, tiled})
    for (const MediumMode mode : {MediumMode::Rgb, MediumMode::Spectral}) {
        INFO(path << ", " << (mode == MediumMode::Rgb ? "rgb" : "spectral from temperature"));
        const GridMedium dense = GridMedium::load(path, with_layout(MediumLayout::Dense, mode));
        const GridMedium sparse = GridMedium::load(path, with_layout(MediumLayout::Sparse, mode));
        REQUIRE(sparse.layout() == MediumLayout::Sparse);
        const int nc = dense.channel_count();
        REQUIRE(sparse.channel_count() == nc);
        const DenseLattice& L = dense.lattice();
        // Every stored voxel is the dense one; every dense voxel is stored or zero.
        long stored = 0;
        sparse.for_each_voxel([&](int x, int y, int z, const float* v) {
            ++stored;
            if (!same_bits(v, L.voxel(x, y, z), nc)) REQUIRE(same_bits(v, L.voxel(x, y, z), nc));
        });
        long nonzero = 0;
        dense.for_each_voxel([&](int x, int y, int z, const float* v) {
            bool any = false;
            for (int c = 0; c < nc; ++c) any = any || v[c] != 0.0f;
            if (!any) return;
            ++nonzero;
            if (!same_bits(v, sparse.sparse_lattice()->voxel(x, y, z), nc))
                REQUIRE(same_bits(v, sparse.sparse_lattice()->voxel(x, y, z), nc));
        });
        CHECK(nonzero > 5000);
        CHECK(stored < long(L.nx) * L.ny * L.nz / 20);  // a few percent of the box
        CHECK(sparse.stored_bytes() * 20 < dense.stored_bytes());
        // Samples near the balls, bit for bit.
        std::mt19937 rng(11);
        std::uniform_real_distribution<double> u(-1.0, 1.0);
        std::vector<float> a(static_cast<std::size_t>(nc)), c(static_cast<std::size_t>(nc));
        for (const openvdb::Coord centre : {openvdb::Coord(-70, 3, -9), openvdb::Coord(60, 40, 120), openvdb::Coord(127, -64, 5)})
            for (int i = 0; i < 20000; ++i) {
                const Vec3 p = Vec3(centre.x(), centre.y(), centre.z()) * 0.01 + Vec3(u(rng), u(rng), u(rng)) * 0.13;
                dense.sample(p, a.data());
                sparse.sample(p, c.data());
                if (!same_bits(a.data(), c.data(), nc)) REQUIRE(same_bits(a.data(), c.data(), nc));
            }
    }
}

TEST_CASE("Auto keeps small dense volumes dense and takes sparse bricks for sparse ones", "[medium][sparse]") {
    initialize_vdb();
    const std::string dir = test::scratch_dir("sparse_auto").string();
    const GridMedium one = GridMedium::load(write_balls(dir, "one", {{{0, 0, 0}, 20}}), MediumOptions());
    CHECK(one.layout() == MediumLayout::Dense);
    const GridMedium two = GridMedium::load(write_balls(dir, "two", {{{0, 0, 0}, 12}, {{300, 300, 300}, 12}}), MediumOptions());
    CHECK(two.layout() == MediumLayout::Sparse);
}

TEST_CASE("memory follows the active voxels: one active set in boxes of 256, 1024 and 4096 voxels a side",
          "[medium][sparse]") {
    initialize_vdb();
    const std::string dir = test::scratch_dir("sparse_boxes").string();
    std::vector<std::uint64_t> bytes;
    for (const int side : {256, 1024, 4096}) {
        // Two balls of radius 12 at opposite corners (negative indices on one side).
        const int lo = -side / 2 + 12, hi = side / 2 - 13;
        const std::string path = write_balls(dir, "box" + std::to_string(side), {{{lo, lo, lo}, 12}, {{hi, hi, hi}, 12}});
        const GridMedium m = GridMedium::load(path, MediumOptions());
        REQUIRE(m.layout() == MediumLayout::Sparse);
        CHECK(m.lattice().nx == side - 2);  // the balls' outer voxels at radius 12 are zero
        bytes.push_back(m.stored_bytes());
        INFO("box " << side << ": " << m.stored_bytes() << " bytes");
        CHECK(m.load_peak_bytes() < 64u << 20);
    }
    // The 4096³ box would need 4094³ × 16 bytes ≈ 1 TiB dense.
    CHECK(double(bytes[2]) < 1.2 * double(bytes[0]));
    CHECK(double(bytes[1]) < 1.2 * double(bytes[0]));
}

TEST_CASE("a medium whose box would need a terabyte dense renders each part as its own dense file does",
          "[medium][sparse][render]") {
    initialize_vdb();
    const std::string dir = test::scratch_dir("sparse_far").string();
    // Ball a with small markers 0.6 m off in ±z and +x, so that a lies inside its own
    // file's box too (not on the faces, where the box's outer half voxel clamps), and
    // the rays start inside both boxes: their step lattices start at the same point.
    const Ball a{{-3000, -2500, -3000}, 14}, b{{1000, 1200, 1000}, 10};
    const Ball m0{{-3000, -2500, -3060}, 3}, m1{{-3000, -2500, -2940}, 3}, m2{{-2940, -2500, -3000}, 3};
    const GridMedium both = GridMedium::load(write_balls(dir, "both", {a, m0, m1, m2, b}), MediumOptions());
    REQUIRE(both.layout() == MediumLayout::Sparse);
    CHECK(double(both.lattice().nx) * both.lattice().ny * both.lattice().nz * 16.0 > 24.0 * (1ull << 30));
    const GridMedium alone = GridMedium::load(write_balls(dir, "a", {a, m0, m1, m2}), with_layout(MediumLayout::Dense));
    MarchSettings s;
    s.step_m = both.auto_step_m();
    const Marcher far(both, s), near(alone, s);
    // Rays through ball a from outside its own box, stopping before ball b's region.
    std::mt19937 rng(2);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const Vec3 centre = Vec3(a.c.x(), a.c.y(), a.c.z()) * 0.01;
    double total = 0.0;
    for (int i = 0; i < 2000; ++i) {
        // |Δz| from the centre stays under 0.1 + 2·0.2 = 0.5 m: the markers are not crossed.
        const Vec3 o = centre + Vec3(0.5, 0.1 * u(rng), 0.1 * u(rng));
        Vec3 d = centre + Vec3(0.0, 0.1 * u(rng), 0.1 * u(rng)) - o;
        d = d * (1.0 / std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z));
        float L_far[3], L_near[3];
        const MarchResult rf = far.integrate({o, d}, 0.0, 1.0, L_far);
        const MarchResult rn = near.integrate({o, d}, 0.0, 1.0, L_near);
        // The march places samples by index-space floats (q = q_start + t·dq): across the
        // far box's 4000+ voxels one rounding is 2⁻²⁴·4096 ≈ 2.4·10⁻⁴ voxel, against
        // 2⁻²⁴·64 in the ball's own box: the samples sit up to ≈ 5·10⁻⁴ voxel apart.
        // The fields change by up to a fifth of their value per voxel inside the ball:
        // the renders may differ by ≈ 10⁻⁴ of the radiance.
        for (int c = 0; c < 3; ++c)
            REQUIRE(double(L_far[c]) == Approx(double(L_near[c])).epsilon(1e-4).margin(1e-9));
        CHECK(double(rf.transmittance) == Approx(double(rn.transmittance)).epsilon(1e-4).margin(1e-9));
        total += double(L_near[0]);
    }
    CHECK(total > 0.0);
}

TEST_CASE("a file with a grid on another lattice is read sparse through dense blocks, the same voxels",
          "[medium][sparse]") {
    initialize_vdb();
    const std::string dir = test::scratch_dir("sparse_resampled").string();
    // Emission (the reference) on 1 cm voxels, density on 2 cm voxels offset by a
    // quarter voxel: the density is resampled, so the load fills dense blocks.
    auto emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    emission->setName("emission");
    emission->setTransform(openvdb::math::Transform::createLinearTransform(0.01));
    auto density = openvdb::FloatGrid::create(0.0f);
    density->setName("density");
    auto xf = openvdb::math::Transform::createLinearTransform(0.02);
    xf->postTranslate(openvdb::Vec3d(0.005, 0.0, -0.005));
    density->setTransform(xf);
    auto e = emission->getAccessor();
    auto d = density->getAccessor();
    for (const openvdb::Coord c : {openvdb::Coord(0, 0, 0), openvdb::Coord(150, 20, 90)})
        for (int z = -10; z <= 10; ++z)
            for (int y = -10; y <= 10; ++y)
                for (int x = -10; x <= 10; ++x) {
                    const double w = 1.0 - (x * x + y * y + z * z) / 100.0;
                    if (w <= 0.0) continue;
                    e.setValue(c.offsetBy(x, y, z), openvdb::Vec3s(float(w), float(0.5 * w), 0.25f));
                    d.setValue(openvdb::Coord((c.x() + x) / 2, (c.y() + y) / 2, (c.z() + z) / 2), float(3.0 * w));
                }
    const std::string path = dir + "/resampled.vdb";
    write_vdb_atomic(path, {emission, density}, openvdb::MetaMap());
    const GridMedium dense = GridMedium::load(path, with_layout(MediumLayout::Dense));
    const GridMedium sparse = GridMedium::load(path, with_layout(MediumLayout::Sparse));
    REQUIRE(sparse.layout() == MediumLayout::Sparse);
    long nonzero = 0;
    dense.for_each_voxel([&](int x, int y, int z, const float* v) {
        if (v[0] == 0.0f && v[1] == 0.0f && v[2] == 0.0f && v[3] == 0.0f) return;
        ++nonzero;
        if (!same_bits(v, sparse.sparse_lattice()->voxel(x, y, z), 4))
            REQUIRE(same_bits(v, sparse.sparse_lattice()->voxel(x, y, z), 4));
    });
    CHECK(nonzero > 4000);
    sparse.for_each_voxel([&](int x, int y, int z, const float* v) {
        if (!same_bits(v, dense.lattice().voxel(x, y, z), 4)) REQUIRE(same_bits(v, dense.lattice().voxel(x, y, z), 4));
    });
}

TEST_CASE("a rotated file's sparse bricks follow its nodes, not its box, and hold the dense voxels",
          "[medium][sparse]") {
    initialize_vdb();
    const std::string dir = test::scratch_dir("sparse_rotated").string();
    // Two balls 120 voxels apart on a map rotated 0.6 rad about y and scaled 1 × 1.3 × 1:
    // the reference grid's voxels are not cubes, so every grid is resampled.
    auto emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    emission->setName("emission");
    auto density = openvdb::FloatGrid::create(0.0f);
    density->setName("density");
    auto xf = openvdb::math::Transform::createLinearTransform(0.01);
    xf->preScale(openvdb::Vec3d(1.0, 1.3, 1.0));
    xf->preRotate(0.6, openvdb::math::Y_AXIS);
    emission->setTransform(xf);
    density->setTransform(xf->copy());
    auto e = emission->getAccessor();
    auto d = density->getAccessor();
    for (const openvdb::Coord c : {openvdb::Coord(0, 0, 0), openvdb::Coord(120, 60, -90)})
        for (int z = -8; z <= 8; ++z)
            for (int y = -8; y <= 8; ++y)
                for (int x = -8; x <= 8; ++x) {
                    const double w = 1.0 - (x * x + y * y + z * z) / 64.0;
                    if (w <= 0.0) continue;
                    e.setValue(c.offsetBy(x, y, z), openvdb::Vec3s(float(w), float(0.5 * w), 0.25f));
                    d.setValue(c.offsetBy(x, y, z), float(3.0 * w));
                }
    const std::string path = dir + "/rotated.vdb";
    write_vdb_atomic(path, {emission, density}, openvdb::MetaMap());
    const GridMedium dense = GridMedium::load(path, with_layout(MediumLayout::Dense));
    const GridMedium chosen = GridMedium::load(path, MediumOptions());
    REQUIRE(chosen.layout() == MediumLayout::Sparse);
    CHECK(chosen.stored_bytes() * 4 < dense.stored_bytes());
    long nonzero = 0;
    dense.for_each_voxel([&](int x, int y, int z, const float* v) {
        if (v[0] == 0.0f && v[1] == 0.0f && v[2] == 0.0f && v[3] == 0.0f) return;
        ++nonzero;
        if (!same_bits(v, chosen.sparse_lattice()->voxel(x, y, z), 4))
            REQUIRE(same_bits(v, chosen.sparse_lattice()->voxel(x, y, z), 4));
    });
    CHECK(nonzero > 2000);
}

TEST_CASE("a bad value is reported alike from either layout", "[medium][sparse]") {
    initialize_vdb();
    const std::string dir = test::scratch_dir("sparse_nan").string();
    auto emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    emission->setName("emission");
    auto density = openvdb::FloatGrid::create(0.0f);
    density->setName("density");
    auto e = emission->getAccessor();
    auto d = density->getAccessor();
    for (const openvdb::Coord c : {openvdb::Coord(0, 0, 0), openvdb::Coord(200, 10, 30)})
        for (int z = -9; z <= 9; ++z)
            for (int y = -9; y <= 9; ++y)
                for (int x = -9; x <= 9; ++x) {
                    e.setValue(c.offsetBy(x, y, z), openvdb::Vec3s(1.0f, 0.5f, 0.25f));
                    d.setValue(c.offsetBy(x, y, z), 2.0f);
                }
    // Two NaNs: one on a brick's first voxel (also in the +1 layers of seven other
    // bricks' windows), one inside.
    d.setValue(openvdb::Coord(0, 0, 0), std::numeric_limits<float>::quiet_NaN());
    d.setValue(openvdb::Coord(3, 2, 1), std::numeric_limits<float>::quiet_NaN());
    const std::string path = dir + "/nan.vdb";
    write_vdb_atomic(path, {emission, density}, openvdb::MetaMap());
    const auto message = [&](MediumLayout layout) {
        try {
            GridMedium::load(path, with_layout(layout));
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    const std::string dense = message(MediumLayout::Dense);
    CHECK_THAT(dense, Catch::Contains("grid 'density' holds 2 non-finite or negative values of"));
    CHECK(message(MediumLayout::Sparse) == dense);
}
