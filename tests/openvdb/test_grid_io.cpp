#include "support/scratch_dir.hpp"
#include "pyre/core/error.hpp"
#include "pyre/openvdb/grid_io.hpp"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include <sys/stat.h>

namespace fs = std::filesystem;

namespace {
fs::path scratch_dir(const std::string& name) { return pyre::test::scratch_dir("grid_io_" + name); }
}  // namespace

TEST_CASE("VDB round trip is atomic and keeps grids", "[grid_io]") {
    pyre::initialize_vdb();
    const fs::path dir = scratch_dir("grid_io");
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setName("temperature");
    grid->tree().setValue(openvdb::Coord(1, 2, 3), 1500.0f);
    const std::string path = (dir / "a.vdb").string();
    pyre::write_vdb_atomic(path, {grid}, openvdb::MetaMap());
    const auto file = pyre::read_vdb(path);
    const auto t = pyre::require_float_grid(file, "temperature");
    CHECK(t->tree().getValue(openvdb::Coord(1, 2, 3)) == 1500.0f);
    // Only the final file remains: no temporary left beside it.
    int entries = 0;
    for (const auto& e : fs::directory_iterator(dir)) (void)e, ++entries;
    CHECK(entries == 1);
    CHECK_THROWS_WITH(pyre::require_float_grid(file, "density"),
                      Catch::Contains("no grid named 'density'") &&
                          Catch::Contains("temperature (float)"));
    CHECK_THROWS_WITH(pyre::require_vec3_grid(file, "temperature"),
                      Catch::Contains("holds float values"));
}

TEST_CASE("bad VDB inputs are named and explained", "[grid_io]") {
    const fs::path dir = scratch_dir("grid_io_bad");
    CHECK_THROWS_WITH(pyre::read_vdb((dir / "missing.vdb").string()),
                      Catch::Contains("missing.vdb") && Catch::Contains("no such file"));
    { std::ofstream(dir / "text.vdb") << "hello, not a vdb"; }
    CHECK_THROWS_WITH(pyre::read_vdb((dir / "text.vdb").string()),
                      Catch::Contains("not an OpenVDB file"));
    // A FIFO would block the reader for ever.
    REQUIRE(::mkfifo((dir / "fifo.vdb").c_str(), 0600) == 0);
    CHECK_THROWS_WITH(pyre::read_vdb((dir / "fifo.vdb").string()),
                      Catch::Contains("fifo.vdb: not a regular file"));
    // A truncated copy of a valid file.
    pyre::initialize_vdb();
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setName("temperature");
    for (int i = 0; i < 64; ++i) grid->tree().setValue(openvdb::Coord(i, i, i), float(i));
    const std::string good = (dir / "good.vdb").string();
    pyre::write_vdb_atomic(good, {grid}, openvdb::MetaMap());
    const auto size = fs::file_size(good);
    fs::copy_file(good, dir / "cut.vdb");
    fs::resize_file(dir / "cut.vdb", size / 2);
    CHECK_THROWS_WITH(pyre::read_vdb((dir / "cut.vdb").string()),
                      Catch::Contains("truncated or corrupt"));
    CHECK_THROWS_WITH(
        pyre::write_vdb_atomic((dir / "nodir" / "x.vdb").string(), {grid}, openvdb::MetaMap()),
        Catch::Contains("does not exist"));
}

TEST_CASE("grids sharing one tree (instanced aliases such as vel/velocity) read back", "[grid_io]") {
    pyre::initialize_vdb();
    const fs::path dir = scratch_dir("grid_io_instance");
    auto vel = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    vel->setName("vel");
    vel->tree().setValue(openvdb::Coord(4, 5, 6), openvdb::Vec3s(1.0f, 2.0f, 3.0f));
    auto alias = vel->copyGrid();  // shares the tree: OpenVDB writes it as an instance
    alias->setName("velocity");
    const std::string path = (dir / "instanced.vdb").string();
    pyre::write_vdb_atomic(path, {vel, alias}, openvdb::MetaMap());
    const auto file = pyre::read_vdb(path);
    const auto v = pyre::require_vec3_grid(file, "velocity");
    CHECK(v->tree().getValue(openvdb::Coord(4, 5, 6)) == openvdb::Vec3s(1.0f, 2.0f, 3.0f));
}
