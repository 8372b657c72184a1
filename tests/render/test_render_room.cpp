// The room the walls are: the simulation domain a file records (pyre:domain_min_m,
// pyre:domain_max_m), else the medium's active box; the ceiling lit when asked.
#include "pyre/core/error.hpp"
#include "pyre/render/marcher.hpp"
#include "pyre/render/walls.hpp"
#include "support/room_fixtures.hpp"
#include "support/scratch_dir.hpp"

#include <catch2/catch.hpp>

#include <openvdb/openvdb.h>

using namespace pyre;
namespace room = pyre::test::room;

namespace {
// The hot voxel: centre (0.5, 0.3, 0.5) m, a small blob inside the 1 x 2 x 1 m domain.
constexpr std::array<int, 3> hot{10, 6, 10};

std::string point_fire(const std::string& name, const openvdb::MetaMap& meta) {
    const std::string path = (test::scratch_dir("render_room") / name).string();
    room::write_point_fire(path, hot, meta);
    return path;
}

GridMedium load_point_fire(const std::string& name, const openvdb::MetaMap& meta) {
    return GridMedium::load(point_fire(name, meta), MediumOptions{});
}

// The radiance of `ray` through a marcher with exact walls on `faces`.
float march_red(const GridMedium& m, const Ray& ray, const std::array<bool, 6>& faces) {
    WallSettings ws;
    ws.method = WallMethod::Exact;
    ws.enabled = faces;
    const WallLighting walls(m, ws);
    MarchSettings ms;
    ms.step_m = m.auto_step_m();
    const Marcher marcher(m, ms, &walls);
    float L[3];
    marcher.integrate(ray, 0.0, 1e9, L);
    return L[0];
}

constexpr std::array<bool, 6> floor_and_sides{{true, true, true, false, true, true}};
constexpr std::array<bool, 6> all_faces{{true, true, true, true, true, true}};
}  // namespace

TEST_CASE("walls of a file with the simulation domain are the domain, not the active box",
          "[render][walls][room]") {
    const GridMedium m = load_point_fire("domain.vdb", room::domain_metadata(room::domain_m));
    REQUIRE(m.domain_box());
    // The active box is the one voxel, widened by half a voxel; the room is the domain.
    const Vec3 src = room::source_m(hot);
    CHECK(m.bounds().lo.x == Approx(src.x - 0.5 * room::voxel_m));
    CHECK(m.bounds().hi.y == Approx(src.y + 0.5 * room::voxel_m));
    const WallRoom r = wall_room(m);
    CHECK(r.from_domain);
    for (int a = 0; a < 3; ++a) {
        CHECK(r.box.lo[a] == room::domain_m.lo[a]);
        CHECK(r.box.hi[a] == room::domain_m.hi[a]);
    }
    CHECK(describe_wall_room(r) == "simulation domain (0, 0, 0)-(1, 2, 1) m");

    // A ray from outside the room to a floor point far from the blob ends on the domain's
    // floor and sees exactly the Lambertian reflection of the point source there.
    const Vec3 target(0.2, 0.0, 0.3), eye(0.4, 1.0, 3.0);
    const Ray ray{eye, normalize(target - eye)};
    const double expected = room::wall_radiance(0.5, room::intensity(0), src, target, Vec3(0, 1, 0));
    CHECK(march_red(m, ray, floor_and_sides) == Approx(expected).epsilon(1e-5));
    CHECK(expected > 0.0);
}

TEST_CASE("walls of a file without the domain fall back to the active box", "[render][walls][room]") {
    const GridMedium m = load_point_fire("no_domain.vdb", openvdb::MetaMap());
    CHECK_FALSE(m.domain_box());
    const WallRoom r = wall_room(m);
    CHECK_FALSE(r.from_domain);
    for (int a = 0; a < 3; ++a) {
        CHECK(r.box.lo[a] == m.bounds().lo[a]);
        CHECK(r.box.hi[a] == m.bounds().hi[a]);
    }
    CHECK(describe_wall_room(r).rfind("active box (", 0) == 0);
    // The ray that sees the domain's floor misses this room: black.
    const Vec3 target(0.2, 0.0, 0.3), eye(0.4, 1.0, 3.0);
    CHECK(march_red(m, Ray{eye, normalize(target - eye)}, all_faces) == 0.0f);
    // A ray onto the active box's floor crosses the box (emission e, no absorption)
    // and then sees the reflection there.
    const Vec3 src = room::source_m(hot);
    const Vec3 floor_point(src.x + 0.01, m.bounds().lo.y, src.z - 0.015);
    const Vec3 above(floor_point.x, 1.0, floor_point.z + 0.2);
    const Ray down{above, normalize(floor_point - above)};
    const BoxHit chord = intersect(down, m.bounds());
    REQUIRE(chord.exit_face == BoxFace::YLow);
    const double expected = double(room::emission_per_m[0]) * (chord.t_exit - chord.t_enter) +
                            room::wall_radiance(0.5, room::intensity(0), src, down.at(chord.t_exit), Vec3(0, 1, 0));
    CHECK(march_red(m, down, floor_and_sides) == Approx(expected).epsilon(1e-4));
}

TEST_CASE("the ceiling of the room is lit when asked, by the inverse-square law",
          "[render][walls][room]") {
    const GridMedium m = load_point_fire("ceiling.vdb", room::domain_metadata(room::domain_m));
    const Vec3 src = room::source_m(hot);
    // From inside the room, up at the ceiling (y = 2 m) off the source's vertical.
    const Vec3 eye(0.5, 1.0, 0.5), ceiling_point(0.7, 2.0, 0.4);
    const Ray up{eye, normalize(ceiling_point - eye)};
    const double expected = room::wall_radiance(0.5, room::intensity(0), src, ceiling_point, Vec3(0, -1, 0));
    CHECK(march_red(m, up, floor_and_sides) == 0.0f);  // the default faces: no ceiling
    CHECK(march_red(m, up, all_faces) == Approx(expected).epsilon(1e-5));
    // 0.5 · 5e-3 W/sr · cosθ / (π r²) with r = 1.715 m, cosθ = 0.991.
    CHECK(expected == Approx(2.684e-4).epsilon(1e-3));

    // Straight above and straight below the source, the ceiling (1.7 m away) receives
    // (0.3 / 1.7)² of what the floor (0.3 m away) does.
    WallSettings ws;
    ws.method = WallMethod::Exact;
    ws.enabled = all_faces;
    const WallLighting walls(m, ws);
    float E_ceiling[3], E_floor[3];
    walls.irradiance(BoxFace::YHigh, Vec3(src.x, 2.0, src.z), E_ceiling);
    walls.irradiance(BoxFace::YLow, Vec3(src.x, 0.0, src.z), E_floor);
    CHECK(E_ceiling[0] == Approx(room::intensity(0) / (1.7 * 1.7)).epsilon(1e-5));
    CHECK(E_ceiling[0] / E_floor[0] == Approx((0.3 / 1.7) * (0.3 / 1.7)).epsilon(1e-5));
}

TEST_CASE("a half-written or empty domain in the metadata is an error naming file and key",
          "[render][walls][room][errors]") {
    openvdb::MetaMap only_min;
    only_min.insertMeta(domain_min_key, openvdb::Vec3DMetadata(openvdb::Vec3d(0.0)));
    const std::string half = point_fire("half.vdb", only_min);
    CHECK_THROWS_WITH(GridMedium::load(half, MediumOptions{}),
                      Catch::Contains(half) && Catch::Contains("'pyre:domain_max_m' is missing"));
    openvdb::MetaMap flat;
    flat.insertMeta(domain_min_key, openvdb::Vec3DMetadata(openvdb::Vec3d(0.0, 1.0, 0.0)));
    flat.insertMeta(domain_max_key, openvdb::Vec3DMetadata(openvdb::Vec3d(1.0, 1.0, 1.0)));
    const std::string empty = point_fire("empty.vdb", flat);
    CHECK_THROWS_WITH(GridMedium::load(empty, MediumOptions{}),
                      Catch::Contains(empty) && Catch::Contains("must lie below"));
    try {
        GridMedium::load(empty, MediumOptions{});
        FAIL("no error");
    } catch (const Error& e) {
        CHECK(e.kind() == ErrorKind::InputFile);
    }
}
