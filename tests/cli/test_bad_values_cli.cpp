// Non-finite and negative values, as a user meets them: NaN, Inf or negative density,
// emission and temperature voxels in a VDB are exit 5 naming the file, the grid, the
// count and the first voxel, in `pyre bake` and `pyre render`; a density so large that
// the emission overflows is exit 5 too, and an exposure that overflows is exit 2;
// options out of their range are exit 2 naming them. No output is written.
#include "support/scratch_dir.hpp"
#include "pyre/openvdb/grid_io.hpp"

#include <catch2/catch.hpp>
#include <openvdb/tools/LevelSetSphere.h>

#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

struct Run {
    int code;
    std::string err;
};

// `pyre -q ARGS` in `dir`, after the shell commands `setup` (a limit such as ulimit -v,
// which then applies to pyre alone).
Run run_pyre(const fs::path& dir, const std::string& args, const std::string& setup = "") {
    const fs::path err = dir / "err.txt";
    const std::string cmd = "cd '" + dir.string() + "' && (" + setup + " env -u OCIO '" + PYRE_BINARY + "' -q " +
                            args + ") 2>'" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    std::ifstream in(err);
    std::stringstream s;
    s << in.rdbuf();
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, s.str()};
}

// 8^3 voxels of 1500 K, density 1 and emission 1, one voxel (3, 4, 5) replaced.
void write_volume(const fs::path& path, const std::string& bad_grid, float bad_value) {
    pyre::initialize_vdb();
    openvdb::GridPtrVec grids;
    for (const char* name : {"temperature", "density"}) {
        auto g = openvdb::FloatGrid::create(0.0f);
        g->setName(name);
        g->fill(openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(7)), name[0] == 't' ? 1500.0f : 1.0f);
        g->tree().voxelizeActiveTiles();
        if (bad_grid == name) g->tree().setValue(openvdb::Coord(3, 4, 5), bad_value);
        g->setTransform(openvdb::math::Transform::createLinearTransform(0.05));
        grids.push_back(g);
    }
    auto e = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    e->setName("emission");
    e->fill(openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(7)), openvdb::Vec3s(1.0f));
    e->tree().voxelizeActiveTiles();
    if (bad_grid == "emission") e->tree().setValue(openvdb::Coord(3, 4, 5), openvdb::Vec3s(0.0f, bad_value, 0.0f));
    e->setTransform(openvdb::math::Transform::createLinearTransform(0.05));
    grids.push_back(e);
    openvdb::GridCPtrVec c(grids.begin(), grids.end());
    pyre::write_vdb_atomic(path.string(), c, openvdb::MetaMap());
}

}  // namespace

TEST_CASE("NaN, Inf and negative voxels are exit 5 naming file, grid, count and voxel", "[cli][reliability]") {
    const fs::path dir = pyre::test::scratch_dir("bad_values");
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    struct Case {
        std::string grid;
        float value;
    };
    for (const Case& c : {Case{"density", nan}, Case{"density", inf}, Case{"density", -1.0f}}) {
        INFO(c.grid << " = " << c.value);
        write_volume(dir / "in.vdb", c.grid, c.value);
        // The auto adapting white's survey names the density too (it blamed its own
        // overflowing sums).
        for (const char* adapt : {"none", "auto"}) {
            const Run bake = run_pyre(dir, std::string("bake in.vdb -o out.vdb --adapt ") + adapt);
            INFO("bake --adapt " << adapt << ": " << bake.err);
            CHECK(bake.code == 5);
            CHECK_THAT(bake.err, Catch::Contains("in.vdb") &&
                                     Catch::Contains("grid 'density' holds 1 non-finite or negative") &&
                                     Catch::Contains("first at voxel (3, 4, 5)"));
            CHECK(!fs::exists(dir / "out.vdb"));
        }
        const Run render = run_pyre(dir, "render in.vdb -o out.png --width 16 --height 16");
        INFO("render: " << render.err);
        CHECK(render.code == 5);
        CHECK_THAT(render.err, Catch::Contains("in.vdb: grid 'density' holds 1 non-finite or negative value of 512"));
        CHECK(!fs::exists(dir / "out.png"));
    }
    for (float value : {nan, inf}) {
        write_volume(dir / "in.vdb", "emission", value);
        const Run render = run_pyre(dir, "render in.vdb -o out.exr --width 16 --height 16");
        INFO("render: " << render.err);
        CHECK(render.code == 5);
        CHECK_THAT(render.err, Catch::Contains("in.vdb: grid 'emission' holds 1 non-finite value of 512 voxels") &&
                                   Catch::Contains("first at (0.15, 0.2, 0.25) m"));
        CHECK(!fs::exists(dir / "out.exr"));
    }
    // Temperature: bake's auto adapting white surveys every frame first; its refusal
    // names the first invalid voxel too, as the bake's own check does.
    for (const char* adapt : {"auto", "none"}) {
        write_volume(dir / "in.vdb", "temperature", nan);
        const Run bake = run_pyre(dir, std::string("bake in.vdb -o out.vdb --adapt ") + adapt);
        INFO("bake --adapt " << adapt << ": " << bake.err);
        CHECK(bake.code == 5);
        CHECK_THAT(bake.err, Catch::Contains("in.vdb: grid 'temperature' has invalid temperatures (1 NaN, 0 Inf, "
                                             "0 negative of 512 active voxels, first at voxel (3, 4, 5))"));
        CHECK(!fs::exists(dir / "out.vdb"));
    }
    // Temperature in spectral mode: the same policy as bake's.
    write_volume(dir / "in.vdb", "temperature", nan);
    const Run spectral = run_pyre(dir, "render in.vdb -o out.exr --mode spectral --width 16 --height 16");
    INFO("spectral: " << spectral.err);
    CHECK(spectral.code == 5);
    CHECK_THAT(spectral.err, Catch::Contains("grid 'temperature' holds 1 non-finite or negative"));
}

TEST_CASE("an absorption per density that overflows sigma_a is exit 5, not NaN pixels", "[cli][reliability]") {
    const fs::path dir = pyre::test::scratch_dir("sigma_a_overflow");
    write_volume(dir / "in.vdb", "", 0.0f);
    for (const char* mode : {"rgb", "spectral"}) {
        const Run r = run_pyre(dir, std::string("render in.vdb -o out.exr --width 16 --height 16 --mode ") + mode +
                                        " --sigma-a-per-density 1e39");
        INFO(mode << ": " << r.err);
        CHECK(r.code == 5);
        CHECK_THAT(r.err, Catch::Contains("in.vdb: grid 'density' holds 512 non-finite") &&
                              Catch::Contains("absorption per density 1e+39 /m") && Catch::Contains("overflows"));
        CHECK(!fs::exists(dir / "out.exr"));
    }
    REQUIRE(run_pyre(dir, "render in.vdb -o out.exr --width 16 --height 16 --sigma-a-per-density 1e38").code == 0);
}

TEST_CASE("a fuel level set with NaN or Inf is exit 5 with the count, as temperature and density are",
          "[cli][reliability]") {
    const fs::path dir = pyre::test::scratch_dir("fuel_nan");
    pyre::initialize_vdb();
    auto T = openvdb::FloatGrid::create(300.0f);
    T->setName("temperature");
    T->fill(openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(15)), 1800.0f);
    auto fuel = openvdb::FloatGrid::create(0.1f);
    fuel->setName("fuel");
    fuel->setGridClass(openvdb::GRID_LEVEL_SET);
    for (int i = 0; i < 16; ++i)
        for (int j = 0; j < 16; ++j)
            for (int k = 0; k < 16; ++k) fuel->tree().setValue(openvdb::Coord(i, j, k), 0.02f * float(j - 8));
    for (int i = 0; i < 3; ++i) fuel->tree().setValue(openvdb::Coord(i, 2, 4), std::numeric_limits<float>::quiet_NaN());
    for (auto g : {T, fuel}) g->setTransform(openvdb::math::Transform::createLinearTransform(0.02));
    pyre::write_vdb_atomic((dir / "in.vdb").string(), {T, fuel}, openvdb::MetaMap());
    const Run r = run_pyre(dir, "bake in.vdb -o out.vdb --adapt none");
    INFO(r.err);
    CHECK(r.code == 5);
    CHECK_THAT(r.err, Catch::Contains("in.vdb") && Catch::Contains("'fuel'") &&
                          Catch::Contains("holds 3 non-finite values of 4096 active voxels (first at voxel (0, 2, 4))"));
    CHECK(!fs::exists(dir / "out.vdb"));
}

TEST_CASE("overflowing emission is exit 5 and an overflowing exposure exit 2", "[cli][reliability]") {
    const fs::path dir = pyre::test::scratch_dir("overflow");
    write_volume(dir / "in.vdb", "density", 3e38f);
    const Run big = run_pyre(dir, "bake in.vdb -o out.vdb --adapt none");
    INFO(big.err);
    CHECK(big.code == 5);
    CHECK_THAT(big.err, Catch::Contains("overflows 32-bit floats in 1 voxels (first at voxel (3, 4, 5))"));
    CHECK(!fs::exists(dir / "out.vdb"));
    write_volume(dir / "in.vdb", "", 0.0f);
    const Run exposure = run_pyre(dir, "bake in.vdb -o out.vdb --exposure 10000");
    INFO(exposure.err);
    CHECK(exposure.code == 2);
    CHECK_THAT(exposure.err, Catch::Contains("--exposure: must lie in -64..64 EV"));
    CHECK(!fs::exists(dir / "out.vdb"));
    // The good volume bakes.
    CHECK(run_pyre(dir, "bake in.vdb -o out.vdb").code == 0);
}

TEST_CASE("degenerate voxel sizes are exit 3 naming the file, the grid and the size", "[cli][reliability]") {
    const fs::path dir = pyre::test::scratch_dir("voxel_size");
    write_volume(dir / "good.vdb", "", 0.0f);
    std::string bytes;
    {
        std::ifstream in(dir / "good.vdb", std::ios::binary);
        std::stringstream s;
        s << in.rdbuf();
        bytes = s.str();
    }
    // The transform's voxel size and scale are stored as doubles: every 0.05 of the
    // file's maps replaced by the degenerate value (the inverse scales keep theirs, as
    // in a corrupt file).
    const double written = 0.05;
    std::string pattern(sizeof written, '\0');
    std::memcpy(pattern.data(), &written, sizeof written);
    REQUIRE(bytes.find(pattern) != std::string::npos);
    for (const double h : {0.0, -0.05, std::numeric_limits<double>::quiet_NaN(), 1e-300, 1e300}) {
        INFO("voxel size " << h);
        std::string mutant = bytes;
        std::string value(sizeof h, '\0');
        std::memcpy(value.data(), &h, sizeof h);
        for (auto at = mutant.find(pattern); at != std::string::npos; at = mutant.find(pattern, at + 1))
            mutant.replace(at, pattern.size(), value);
        std::ofstream(dir / "in.vdb", std::ios::binary) << mutant;
        for (const char* command : {"render in.vdb -o out.exr --width 16 --height 16", "bake in.vdb -o out.vdb"}) {
            const Run r = run_pyre(dir, command);
            INFO(command << ": " << r.err);
            CHECK(r.code == 3);
            CHECK_THAT(r.err, Catch::Contains("in.vdb") && Catch::Contains("has voxels of") &&
                                  Catch::Contains("between 1 nm and 1000 km"));
        }
        CHECK(!fs::exists(dir / "out.exr"));
        CHECK(!fs::exists(dir / "out.vdb"));
    }
}

TEST_CASE("the library's parameters reach the command line as its flags", "[cli][errors]") {
    // The library names its settings' fields (MarchSettings::step_m, ...); the command
    // line reports the flag that set each one, and only the flag.
    const fs::path dir = pyre::test::scratch_dir("parameter_flags");
    write_volume(dir / "in.vdb", "", 0.0f);
    struct Case {
        std::string args, message;
    };
    const Case cases[] = {
        {"render in.vdb -o o.exr --up 0,0,0", "pyre: error: --up: zero or parallel to the view direction"},
        {"render in.vdb -o o.exr --eye 0.2,0.2,0.2 --look-at 0.2,0.2,0.2", "pyre: error: --eye and --look-at: coincide"},
        // A distance whose square overflows was "--up: zero or parallel".
        {"render in.vdb -o o.exr --eye 1e308,0,0", "pyre: error: --eye and --look-at: lie too far apart"},
        // The field of view as written (it was printed with all 309 digits).
        {"export povray in.vdb -o e --fov 1e308", "pyre: error: --fov: 1e+308: the horizontal field of view"},
        {"render in.vdb -o o.exr --step 1e-9", "pyre: error: --step: 1e-09 m: more than 10000 steps per voxel"},
        {"bake in.vdb -o o.vdb --exposure 100", "pyre: error: --exposure: must lie in -64..64 EV"},
        {"bake in.vdb -o o.vdb --adapt warm", "pyre: error: --adapt: 'warm' is not 'auto', 'none'"},
        {"export povray in.vdb -o e --sigma-a-per-density -1", "pyre: error: --sigma-a-per-density: must be"},
        {"validate povray in.vdb -o v --sigma-a-per-density -1", "pyre: error: --sigma-a-per-density: must be"},
        {"validate povray in.vdb -o v --sweep-voxels 0", "pyre: error: --step-voxels or --sweep-voxels:"},
    };
    for (const Case& c : cases) {
        const Run r = run_pyre(dir, c.args);
        INFO(c.args << "\n" << r.err);
        CHECK(r.code == 2);
        CHECK_THAT(r.err, Catch::StartsWith(c.message));
        CHECK_THAT(r.err, !Catch::Contains("::"));
    }
    // POV-Ray's samples per interval are bounded (100000 ran for minutes).
    const Run samples = run_pyre(dir, "validate povray in.vdb -o v --pov-samples 100000");
    CHECK(samples.code == 2);
    CHECK_THAT(samples.err, Catch::Contains("--pov-samples: Value 100000 not in range 0 to 100"));
}

TEST_CASE("a non-finite pyre:sigma_a_per_density in a file is exit 3 naming the file, in render", "[cli][reliability]") {
    const fs::path dir = pyre::test::scratch_dir("sigma_a_metadata");
    pyre::initialize_vdb();
    auto density = openvdb::FloatGrid::create(0.0f);
    density->setName("density");
    density->fill(openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(7)), 1.0f);
    density->tree().voxelizeActiveTiles();
    density->setTransform(openvdb::math::Transform::createLinearTransform(0.05));
    density->insertMeta("pyre:sigma_a_per_density", openvdb::FloatMetadata(std::numeric_limits<float>::quiet_NaN()));
    auto emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    emission->setName("emission");
    emission->fill(openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(7)), openvdb::Vec3s(1.0f));
    emission->tree().voxelizeActiveTiles();
    emission->setTransform(openvdb::math::Transform::createLinearTransform(0.05));
    pyre::write_vdb_atomic((dir / "nan_meta.vdb").string(), {density, emission}, openvdb::MetaMap());
    const Run r = run_pyre(dir, "render nan_meta.vdb -o o.exr --width 8 --height 8");
    INFO(r.err);
    CHECK(r.code == 3);
    CHECK_THAT(r.err, Catch::Contains("nan_meta.vdb: metadata pyre:sigma_a_per_density must be finite"));
    CHECK(!fs::exists(dir / "o.exr"));
    // The option overrides the file's value, and is the command line's to name.
    const Run fixed = run_pyre(dir, "render nan_meta.vdb -o o.exr --width 8 --height 8 --sigma-a-per-density 1");
    INFO(fixed.err);
    CHECK(fixed.code == 0);
}

namespace {

// write_volume's 8^3 voxels of 1500 K and density 1, with a fuel level set: a plane
// front at y = 4 voxels (negative below), so that bake makes an emission_core.
void write_burning_volume(const fs::path& path) {
    write_volume(path, "", 0.0f);
    openvdb::io::File in(path.string());
    in.open();
    openvdb::GridPtrVec grids = *in.getGrids();
    in.close();
    auto fuel = openvdb::FloatGrid::create(0.1f);
    fuel->setName("fuel");
    for (int x = 0; x < 8; ++x)
        for (int y = 0; y < 8; ++y)
            for (int z = 0; z < 8; ++z) fuel->tree().setValue(openvdb::Coord(x, y, z), (y - 4) * 0.05f);
    fuel->setTransform(openvdb::math::Transform::createLinearTransform(0.05));
    grids.push_back(fuel);
    pyre::write_vdb_atomic(path.string(), openvdb::GridCPtrVec(grids.begin(), grids.end()), openvdb::MetaMap());
}

}  // namespace

TEST_CASE("bake: an overflowing emission_core or auto adaptation is exit 5, out-of-range options exit 2",
          "[cli][reliability]") {
    const fs::path dir = pyre::test::scratch_dir("bake_overflow");
    write_burning_volume(dir / "in.vdb");
    REQUIRE(run_pyre(dir, "bake in.vdb -o out.vdb").code == 0);  // the volume bakes, with its core
    fs::remove(dir / "out.vdb");
    struct Case {
        std::string args;
        int code;
        std::string message;
    };
    const std::vector<Case> cases = {
        // It used to write an emission_core of -inf and inf with exit 0.
        {"--core-radiance 1e308", 5, "grid 'fuel': the baked emission_core overflows 32-bit floats in "},
        // It used to be exit 6, blaming the OCIO config for the white it was given.
        {"--sigma-a-per-density 1e308", 5, "auto adaptation: the emission-weighted temperature of 1 frame(s) is not a "
                                           "finite number"},
        // These used to bake (exit 0) or be exit 5 counting invalid temperatures.
        {"--sigma-a-per-density -1", 2, "--sigma-a-per-density: '-1': expected a number >= 0"},
        {"--temperature-scale -1", 2, "--temperature-scale: '-1': expected a number in (0, 1e+06)"},
        {"--temperature-scale 1e308", 2, "--temperature-scale: '1e308': expected a number in (0, 1e+06)"},
    };
    for (const Case& c : cases) {
        const Run r = run_pyre(dir, "bake in.vdb -o out.vdb " + c.args);
        INFO(c.args << ": " << r.err);
        CHECK(r.code == c.code);
        CHECK_THAT(r.err, Catch::Contains(c.message));
        CHECK(!fs::exists(dir / "out.vdb"));
    }
}

TEST_CASE("out-of-range values of --max-memory and --seed are exit 2 naming the option", "[cli][reliability]") {
    const fs::path dir = pyre::test::scratch_dir("option_ranges");
    write_volume(dir / "in.vdb", "", 0.0f);
    // Each used to render with exit 0, the limit ignored or the seed wrapped.
    for (const std::string& args :
         {std::string("--max-memory -1 render"), std::string("--max-memory 0 render"),
          std::string("--max-memory 99999999999999999999 render"), std::string("render --seed -1"),
          std::string("render --seed 99999999999999999999")}) {
        const Run r = run_pyre(dir, args + " in.vdb -o out.exr --width 8 --height 8");
        INFO(args << ": " << r.err);
        CHECK(r.code == 2);
        CHECK_THAT(r.err, Catch::Contains(args.find("seed") != std::string::npos ? "--seed: '" : "--max-memory: '"));
        CHECK(!fs::exists(dir / "out.exr"));
    }
    CHECK(run_pyre(dir, "--max-memory 8GiB render in.vdb -o out.exr --width 8 --height 8 --seed 7").code == 0);
}

TEST_CASE("an output name longer than the file system allows is exit 4 naming it", "[cli][reliability]") {
    const fs::path dir = pyre::test::scratch_dir("long_name");
    write_volume(dir / "in.vdb", "", 0.0f);
    const std::string name = std::string(252, 'b') + ".exr";  // 256 bytes
    const Run r = run_pyre(dir, "render in.vdb -o " + name + " --width 8 --height 8");
    INFO(r.err);
    CHECK(r.code == 4);  // it used to be exit 1, "internal error: filesystem error"
    CHECK_THAT(r.err, Catch::Contains(name + ": the file name is 256 bytes, more than the 255"));
}

TEST_CASE("a level set given as the density is refused by render and bake naming the grid", "[cli][reliability]") {
    // A level set made by OpenVDB itself: negative inside, as σa it would add light.
    pyre::initialize_vdb();
    const fs::path dir = pyre::test::scratch_dir("level_set_density");
    auto sphere = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(0.3f, openvdb::Vec3f(0.0f), 0.02f);
    sphere->setName("density");
    REQUIRE(sphere->getGridClass() == openvdb::GRID_LEVEL_SET);
    auto temperature = openvdb::FloatGrid::create(300.0f);
    temperature->setName("temperature");
    temperature->setTransform(sphere->transform().copy());
    auto emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    emission->setName("emission");
    emission->setTransform(sphere->transform().copy());
    for (int i = -5; i <= 5; ++i) {
        temperature->tree().setValue(openvdb::Coord(i, 0, 0), 1800.0f);
        emission->tree().setValue(openvdb::Coord(i, 0, 0), openvdb::Vec3s(1.0f));
    }
    pyre::write_vdb_atomic((dir / "in.vdb").string(), {sphere, temperature, emission}, openvdb::MetaMap());
    for (const char* command : {"render in.vdb -o out.exr --width 16 --height 16", "bake in.vdb -o out.vdb"}) {
        const Run r = run_pyre(dir, command);
        INFO(command << ": " << r.err);
        CHECK(r.code == 3);
        CHECK_THAT(r.err, Catch::Contains("in.vdb: grid 'density' is a level set"));
    }
    CHECK(!fs::exists(dir / "out.exr"));
    CHECK(!fs::exists(dir / "out.vdb"));
}

TEST_CASE("a temperature grid in thousands of kelvin (a Mantaflow cache's) is refused with the scale to use",
          "[cli][reliability]") {
    // The grids of a Blender 3.4 Mantaflow cache, written by OpenVDB: temperature 0-3
    // (T / 1000 K), no file metadata.
    pyre::initialize_vdb();
    const fs::path dir = pyre::test::scratch_dir("normalised_temperature");
    const auto xform = openvdb::math::Transform::createLinearTransform(0.02);
    openvdb::GridPtrVec grids;
    for (const char* name : {"density", "flame", "shadow", "temperature"}) {
        auto g = openvdb::FloatGrid::create(0.0f);
        g->setName(name);
        g->setTransform(xform->copy());
        for (int i = 0; i < 10; ++i)
            for (int j = 0; j < 10; ++j)
                g->tree().setValue(openvdb::Coord(i, j, 0), std::string(name) == "temperature" ? 0.3f * float(j) : 0.5f);
        g->setSaveFloatAsHalf(true);
        grids.push_back(g);
    }
    pyre::write_vdb_atomic((dir / "fluid_data_0012.vdb").string(), openvdb::GridCPtrVec(grids.begin(), grids.end()),
                           openvdb::MetaMap());
    const Run r = run_pyre(dir, "bake fluid_data_0012.vdb -o out.vdb");
    INFO(r.err);
    CHECK(r.code == 3);
    CHECK_THAT(r.err, Catch::Contains("fluid_data_0012.vdb: grid 'temperature' peaks at 2.7 K") &&
                          Catch::Contains("Blender Mantaflow cache") && Catch::Contains("--temperature-scale 1000"));
    CHECK(!fs::exists(dir / "out.vdb"));
    // With the scale: 2700 K at the top, and it glows.
    const Run scaled = run_pyre(dir, "bake fluid_data_0012.vdb -o out.vdb --temperature-scale 1000");
    INFO(scaled.err);
    REQUIRE(scaled.code == 0);
    const pyre::VdbFile baked = pyre::read_vdb((dir / "out.vdb").string());
    const auto emission = pyre::require_vec3_grid(baked, "emission");
    float peak = 0.0f;
    for (auto v = emission->cbeginValueOn(); v; ++v) peak = std::max(peak, (*v)[0]);
    CHECK(peak > 0.0f);
    // The baked frame records Blender's voxel convention, so that it is placed as
    // Blender places the cache (voxel i over [i, i + 1)); pyre's own files do not.
    const auto convention = baked.metadata->getMetadata<openvdb::StringMetadata>("pyre:voxel_convention");
    REQUIRE(convention);
    CHECK(convention->value() == "corner");
    REQUIRE(run_pyre(dir, "bake builtin:fire -o own.vdb").code == 0);
    CHECK(!pyre::read_vdb((dir / "own.vdb").string()).metadata->getMetadata<openvdb::StringMetadata>(
        "pyre:voxel_convention"));
}

TEST_CASE("empty arguments are exit 2 naming their position", "[cli][reliability]") {
    const fs::path dir = pyre::test::scratch_dir("empty_arguments");
    // CLI11 would read '' as 0 (--threads: all) or as the default.
    for (const char* args : {"--threads '' bake builtin:fire -o o.vdb", "render x.vdb -o o.exr --step ''",
                             "bake builtin:fire -o o.vdb --temperature-scale ''"}) {
        const Run r = run_pyre(dir, args);
        INFO(args << ": " << r.err);
        CHECK(r.code == 2);
        CHECK_THAT(r.err, Catch::Contains("is empty (after '"));
    }
    CHECK(!fs::exists(dir / "o.vdb"));
}

TEST_CASE("an address-space limit too small to load pyre is exit 2 up front, not a crash", "[cli][reliability]") {
    // ulimit -v of 100 MB aborted in a library's initialiser while loading OpenVDB.
    const fs::path dir = pyre::test::scratch_dir("address_space");
    const Run r = run_pyre(dir, "bake builtin:fire -o o.vdb", "ulimit -v 100000;");
    INFO(r.err);
    CHECK(r.code == 2);  // not 134, the abort it was
    CHECK_THAT(r.err, Catch::Contains("address-space limit (ulimit -v) is 97 MiB"));
}

TEST_CASE("render: a grid named on the command line must exist, and EXR output takes no display or view",
          "[cli][reliability]") {
    const fs::path dir = pyre::test::scratch_dir("render_named_grids");
    write_volume(dir / "in.vdb", "", 0.0f);
    const Run typo = run_pyre(dir, "render in.vdb -o o.exr --width 8 --height 8 --density-grid densty");
    INFO(typo.err);
    CHECK(typo.code == 3);
    CHECK_THAT(typo.err, Catch::Contains("in.vdb: no grid named 'densty' (asked for by name)"));
    const Run core = run_pyre(dir, "render in.vdb -o o.exr --width 8 --height 8 --emission-core-grid emision_core");
    CHECK(core.code == 3);
    // The defaults stay optional: this file has no emission_core, and renders.
    CHECK(run_pyre(dir, "render in.vdb -o o.exr --width 8 --height 8").code == 0);
    fs::remove(dir / "o.exr");
    for (const char* option : {"--view nope", "--display nope", "--view Standard"}) {
        const Run r = run_pyre(dir, std::string("render in.vdb -o o.exr --width 8 --height 8 ") + option);
        INFO(option << ": " << r.err);
        CHECK(r.code == 2);
        CHECK_THAT(r.err, Catch::Contains("EXR output is the raw scene-linear integral"));
    }
    CHECK(!fs::exists(dir / "o.exr"));
}

TEST_CASE("validate scene estimates its memory up front and refuses a volume over the limit", "[cli][reliability]") {
    const fs::path dir = pyre::test::scratch_dir("scene_memory");
    const Run r = run_pyre(dir, "--max-memory 1GiB validate scene turbulent-fire -o v.vdb --size 1024");
    INFO(r.err);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("a 1024^3 turbulent-fire volume (--size 1024) needs about 16 GiB") &&
                          Catch::Contains("1.0 GiB --max-memory"));
    CHECK(!fs::exists(dir / "v.vdb"));
    CHECK(run_pyre(dir, "--max-memory 1GiB validate scene turbulent-fire -o v.vdb --size 32").code == 0);
}
