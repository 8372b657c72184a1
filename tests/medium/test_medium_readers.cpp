// The medium read by pyre's own VDB decoder (GridMedium::load) and by OpenVDB
// (medium_from_openvdb) is the same, bit for bit; what the decoder does not read goes
// to the OpenVDB fallback, and both readers give the same errors.
#include "pyre/core/error.hpp"
#include "pyre/openvdb/grid_io.hpp"
#include "pyre/medium/grid_medium.hpp"
#include "support/scratch_dir.hpp"

#include <catch2/catch.hpp>

#include <openvdb/io/Stream.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

using namespace pyre;
namespace fs = std::filesystem;

namespace {

openvdb::math::Transform::Ptr xform(double h, openvdb::Vec3d offset = openvdb::Vec3d(0.0)) {
    auto t = openvdb::math::Transform::createLinearTransform(h);
    t->postTranslate(offset);
    return t;
}

// Same lattice placement and the same bits in every channel, same metadata-derived values.
void require_same_medium(const GridMedium& a, const GridMedium& b) {
    const DenseLattice& A = a.lattice();
    const DenseLattice& B = b.lattice();
    REQUIRE(A.nx == B.nx);
    REQUIRE(A.ny == B.ny);
    REQUIRE(A.nz == B.nz);
    REQUIRE(A.channel_count == B.channel_count);
    CHECK(A.voxel_size_m == B.voxel_size_m);
    CHECK(A.world_origin.x == B.world_origin.x);
    CHECK(A.world_origin.y == B.world_origin.y);
    CHECK(A.world_origin.z == B.world_origin.z);
    REQUIRE(A.data.size() == B.data.size());
    CHECK(std::memcmp(A.data.data(), B.data.data(), A.data.size() * sizeof(float)) == 0);
    CHECK(a.channel_names() == b.channel_names());
    CHECK(a.colour_space() == b.colour_space());
    CHECK(a.sigma_a_per_density() == b.sigma_a_per_density());
    CHECK(a.adapting_white_K() == b.adapting_white_K());
    CHECK(a.has_density() == b.has_density());
    REQUIRE(a.domain_box().has_value() == b.domain_box().has_value());
    if (a.domain_box())
        for (int axis = 0; axis < 3; ++axis) {
            CHECK(a.domain_box()->lo[axis] == b.domain_box()->lo[axis]);
            CHECK(a.domain_box()->hi[axis] == b.domain_box()->hi[axis]);
        }
}

// The reference: OpenVDB's reader alone (no check by pyre's decoder first).
GridMedium through_openvdb(const std::string& path, const MediumOptions& options) {
    VdbReadOptions unchecked;
    unchecked.through_openvdb = true;
    return medium_from_openvdb(read_vdb(path, unchecked), options);
}

// A fire file: density with a non-zero background, inactive values and tiles at two
// levels, emission (vec3s) and temperature, band grids, metadata on grids and file.
std::string write_fire(const fs::path& dir, double h, openvdb::Vec3d offset, bool half) {
    auto density = openvdb::FloatGrid::create(0.125f);
    density->setName("density");
    auto temperature = openvdb::FloatGrid::create(0.0f);
    temperature->setName("temperature");
    auto emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    emission->setName("emission");
    auto band0 = openvdb::FloatGrid::create(0.0f);
    band0->setName("emission_480nm");
    auto band1 = openvdb::FloatGrid::create(0.0f);
    band1->setName("emission_680nm");
    for (openvdb::GridBase* g : std::initializer_list<openvdb::GridBase*>{
             density.get(), temperature.get(), emission.get(), band0.get(), band1.get()}) {
        g->setTransform(xform(h, offset));
        g->setSaveFloatAsHalf(half);
    }
    auto d = density->getAccessor();
    auto t = temperature->getAccessor();
    auto e = emission->getAccessor();
    auto b0 = band0->getAccessor();
    auto b1 = band1->getAccessor();
    for (int z = -11; z < 19; ++z)
        for (int y = -3; y < 25; ++y)
            for (int x = 2; x < 29; ++x) {
                const openvdb::Coord c(x, y, z);
                const float s = std::sin(0.37f * float(x)) * std::cos(0.23f * float(y)) +
                                0.013f * float(z);
                if ((x + y + z) % 7 == 0) {
                    d.setValueOff(c, 3.0f + s);  // inactive, yet read by the samplers
                } else {
                    d.setValue(c, 1.5f + s);  // > 0: negative densities are refused (exit 5)
                }
                t.setValue(c, 1100.0f + 500.0f * s);
                e.setValue(c, openvdb::Vec3s(2.0f + s, 1.0f + 0.5f * s, 0.25f - 0.1f * s));
                b0.setValue(c, 0.5f + 0.25f * s);
                b1.setValue(c, 0.75f + 0.125f * s);
            }
    density->tree().fill(openvdb::CoordBBox(openvdb::Coord(32, 0, 0), openvdb::Coord(39, 7, 7)), 0.5f);
    density->tree().fill(openvdb::CoordBBox(openvdb::Coord(-128, 0, 0), openvdb::Coord(-1, 127, 127)),
                         0.25f, /*active=*/false);
    emission->tree().fill(openvdb::CoordBBox(openvdb::Coord(32, 0, 0), openvdb::Coord(39, 7, 7)),
                          openvdb::Vec3s(0.125f, 0.25f, 0.5f));
    emission->insertMeta("pyre:emission_colour_space", openvdb::StringMetadata("lin_rec709"));
    density->insertMeta("pyre:sigma_a_per_density", openvdb::DoubleMetadata(3.5));
    openvdb::MetaMap meta;
    meta.insertMeta("pyre:sigma_a_per_density", openvdb::FloatMetadata(2.5f));
    meta.insertMeta("pyre:adapting_white_K", openvdb::DoubleMetadata(1800.0));
    meta.insertMeta("pyre:emission_scale", openvdb::StringMetadata("0.75"));
    meta.insertMeta("pyre:temperature_scale", openvdb::Int32Metadata(2));
    meta.insertMeta(domain_min_key, openvdb::Vec3DMetadata(openvdb::Vec3d(-0.25, -0.5, 0.125)));
    meta.insertMeta(domain_max_key, openvdb::Vec3DMetadata(openvdb::Vec3d(1.75, 1.5, 2.0)));
    const std::string path = (dir / (half ? "fire_half.vdb" : "fire.vdb")).string();
    write_vdb_atomic(path, {temperature, band1, emission, density, band0}, meta);
    return path;
}

}  // namespace

TEST_CASE("pyre's VDB decoder and OpenVDB give the same medium, bit for bit", "[render][medium]") {
    initialize_vdb();
    const fs::path dir = test::scratch_dir("readers_same");
    for (const bool half : {false, true}) {
        INFO("half floats: " << half);
        const std::string path = write_fire(dir, 0.04, openvdb::Vec3d(0.3, -0.2, 1.1), half);
        MediumOptions rgb;
        require_same_medium(GridMedium::load(path, rgb), through_openvdb(path, rgb));
        MediumOptions temperature;
        temperature.mode = MediumMode::Spectral;
        temperature.bands.count = 3;
        require_same_medium(GridMedium::load(path, temperature), through_openvdb(path, temperature));
        MediumOptions bands;  // emission_480nm and emission_680nm: the two bands over 380–780 nm
        bands.mode = MediumMode::Spectral;
        bands.bands.count = 2;
        const GridMedium native = GridMedium::load(path, bands);
        REQUIRE(native.channel_names() ==
                std::vector<std::string>{"sigma_a", "emission_480nm", "emission_680nm"});
        require_same_medium(native, through_openvdb(path, bands));
        // The grid's own σa per density (3.5) wins over the file's (2.5).
        CHECK(native.sigma_a_per_density() == 3.5);
        CHECK(native.adapting_white_K() == 1800.0);
        REQUIRE(native.domain_box());
        CHECK(native.domain_box()->lo.y == -0.5);
        CHECK(native.domain_box()->hi.z == 2.0);
    }
}

TEST_CASE("grids on different lattices are resampled by pyre's decoder as by OpenVDB, and only stream files fall back",
          "[render][medium]") {
    initialize_vdb();
    const fs::path dir = test::scratch_dir("readers_fallback");
    auto density = openvdb::FloatGrid::create(0.0f);
    density->setName("density");
    density->setTransform(xform(0.1));
    auto emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    emission->setName("emission");
    emission->setTransform(xform(0.05));
    for (int z = 0; z < 20; ++z)
        for (int y = 0; y < 20; ++y)
            for (int x = 0; x < 20; ++x) {
                emission->tree().setValue(openvdb::Coord(x, y, z), openvdb::Vec3s(float(x), float(y), 1.0f));
                density->tree().setValue(openvdb::Coord(x / 2, y / 2, z / 2), 0.5f + 0.05f * float(z));
            }
    const std::string path = (dir / "mixed.vdb").string();
    write_vdb_atomic(path, {density, emission}, openvdb::MetaMap());
    const GridMedium native = GridMedium::load(path, MediumOptions{});
    require_same_medium(native, through_openvdb(path, MediumOptions{}));
    CHECK(native.lattice().nx == 20);  // emission's lattice, density resampled onto it

    // The lattice is the emission's (a coarse one here, offset); the finer density,
    // shifted by a third of a voxel and with a non-zero background, is resampled onto
    // it, background included.
    auto coarse = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    coarse->setName("emission");
    coarse->setTransform(xform(0.1, openvdb::Vec3d(0.0, 0.05, -0.1)));
    for (int z = 0; z < 8; ++z)
        for (int y = 0; y < 12; ++y)
            for (int x = 0; x < 9; ++x)
                coarse->tree().setValue(openvdb::Coord(x, y, z), openvdb::Vec3s(float(x * y), float(z), 2.0f));
    auto fine = openvdb::FloatGrid::create(0.25f);
    fine->setName("density");
    fine->setTransform(xform(0.05, openvdb::Vec3d(0.05 / 3, -0.02, 0.3)));
    for (int z = -3; z < 17; ++z)
        for (int y = 0; y < 25; ++y)
            for (int x = 2; x < 19; ++x)
                fine->tree().setValue(openvdb::Coord(x, y, z), 1.0f + 0.1f * float(x) + 0.03f * float(y * (z + 3)));
    const std::string shifted = (dir / "shifted.vdb").string();
    write_vdb_atomic(shifted, {fine, coarse}, openvdb::MetaMap());
    const GridMedium resampled = GridMedium::load(shifted, MediumOptions{});
    require_same_medium(resampled, through_openvdb(shifted, MediumOptions{}));
    CHECK(resampled.lattice().voxel_size_m == 0.1);

    // Files written to a stream go to the fallback, which is told why.
    const std::string stream_path = (dir / "stream.vdb").string();
    {
        std::ofstream os(stream_path, std::ios::binary);
        openvdb::io::Stream(os).write({emission});
    }
    CHECK_THROWS_WITH(GridMedium::load(stream_path, MediumOptions{}),
                      Catch::Contains(stream_path) && Catch::Contains("written to a stream"));
    std::string reason;
    require_same_medium(GridMedium::load(stream_path, MediumOptions{}, &read_medium_openvdb, &reason),
                        through_openvdb(stream_path, MediumOptions{}));
    CHECK(reason.find("written to a stream") != std::string::npos);
    // Nothing else does: a rotated grid is read by pyre's decoder even with a fallback.
    auto rotated = density->deepCopy();
    auto turn = xform(0.1);
    turn->preRotate(0.3, openvdb::math::Y_AXIS);
    rotated->setTransform(turn);
    const std::string rotated_path = (dir / "rotated.vdb").string();
    write_vdb_atomic(rotated_path, {rotated, emission}, openvdb::MetaMap());
    reason.clear();
    CHECK(GridMedium::load(rotated_path, MediumOptions{}, &read_medium_openvdb, &reason).lattice().nx > 0);
    CHECK(reason.empty());
}

TEST_CASE("both readers give the same errors for missing, mistyped and empty grids",
          "[render][medium]") {
    initialize_vdb();
    const fs::path dir = test::scratch_dir("readers_errors");
    auto temperature = openvdb::FloatGrid::create(0.0f);
    temperature->setName("temperature");
    temperature->tree().setValue(openvdb::Coord(1, 2, 3), 1200.0f);
    auto density = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));  // mistyped
    density->setName("density");
    density->tree().setValue(openvdb::Coord(1, 2, 3), openvdb::Vec3s(1.0f));
    auto empty = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    empty->setName("emission");
    const std::string no_emission = (dir / "no_emission.vdb").string();
    write_vdb_atomic(no_emission, {temperature}, openvdb::MetaMap());
    const std::string mistyped = (dir / "mistyped.vdb").string();
    write_vdb_atomic(mistyped, {temperature, density}, openvdb::MetaMap());
    const std::string empty_path = (dir / "empty.vdb").string();
    write_vdb_atomic(empty_path, {empty}, openvdb::MetaMap());
    const std::string not_vdb = (dir / "not.vdb").string();
    std::ofstream(not_vdb) << "not a vdb file\n";
    MediumOptions spectral;
    spectral.mode = MediumMode::Spectral;
    const auto message = [](auto&& load) -> std::string {
        try {
            load();
        } catch (const Error& e) {
            return std::string(e.what()) + " [" + std::to_string(int(e.kind())) + "]";
        }
        return "no error";
    };
    for (const auto& entry : std::vector<std::pair<std::string, MediumOptions>>{
             {no_emission, MediumOptions{}}, {mistyped, spectral}, {empty_path, MediumOptions{}},
             {not_vdb, MediumOptions{}}, {(dir / "missing.vdb").string(), MediumOptions{}}}) {
        // Named copies: C++17 lambdas cannot capture structured bindings.
        const std::string& path = entry.first;
        const MediumOptions& options = entry.second;
        const std::string native = message([&] { GridMedium::load(path, options); });
        const std::string openvdb = message([&] { through_openvdb(path, options); });
        INFO(path);
        CHECK(native == openvdb);
        CHECK(native.find(path) != std::string::npos);
        CHECK(native.find("[3]") != std::string::npos);  // ErrorKind::InputFile
    }
}
