// pyre's own VDB decoder against OpenVDB: the grid listing and its order, duplicate
// names, value types, metadata, transforms and instance grids.
#include "support/vdb_decoder_fixtures.hpp"

using namespace pyre::test::vdb;

namespace {

// A grid of `grid`'s values on transform `xform`.
openvdb::FloatGrid::Ptr on_transform(const std::string& name, openvdb::math::Transform::Ptr xform) {
    auto grid = make_float_grid(0.0f);
    grid->setName(name);
    grid->setTransform(xform);
    return grid;
}

// Overwrites the 16 doubles after the (first) "AffineMap" type name in `path`.
void patch_affine(const fs::path& path, const double m[16]) {
    const std::string bytes = file_bytes(path);
    const auto at = bytes.find("AffineMap");
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    REQUIRE(at != std::string::npos);
    f.seekp(std::streamoff(at + 9));
    f.write(reinterpret_cast<const char*>(m), 16 * sizeof(double));
}

}  // namespace

TEST_CASE("vdb decoder: grid listing, duplicate names, value types and metadata match io::File",
          "[vdb_decoder]") {
    const auto dir = scratch("listing");
    const auto path = dir / "many.vdb";
    auto temperature = openvdb::FloatGrid::create(0.0f);
    temperature->setName("temperature");
    temperature->tree().setValueOn(Coord(1, 2, 3), 1500.0f);
    add_meta(*temperature, "grid");
    auto density = openvdb::FloatGrid::create(0.0f);
    density->setName("density");
    density->tree().setValueOn(Coord(-5, 0, 5), 0.5f);
    auto density2 = openvdb::FloatGrid::create(1.0f);
    density2->setName("density");
    density2->tree().setValueOn(Coord(9, 9, 9), 2.0f);
    auto velocity = openvdb::Vec3SGrid::create();
    velocity->setName("velocity");
    auto d = openvdb::DoubleGrid::create(0.0);
    d->setName("d_double");
    d->tree().setValueOn(Coord(0, 0, 0), 1.0);
    auto i32 = openvdb::Int32Grid::create(0);
    i32->setName("c_int32");
    auto b = openvdb::BoolGrid::create(false);
    b->setName("b_bool");
    auto mask = openvdb::MaskGrid::create();
    mask->setName("a_mask");
    openvdb::MetaMap file_meta;
    add_meta(file_meta, "file");
    write_vdb(path, {temperature, density, velocity, density2, d, i32, b, mask},
              openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK, file_meta);

    const VdbDecoder decoder(path.string());
    openvdb::io::File file(path.string());
    file.open();
    const auto grids = *file.getGrids();
    std::vector<std::string> listed;  // io::File's names without the "[N]" of duplicates
    for (auto it = file.beginName(); it != file.endName(); ++it)
        listed.push_back(it.gridName().substr(0, it.gridName().find('[')));
    compare_metadata(decoder.file_metadata(), *file.getMetadata());
    file.close();

    REQUIRE(decoder.grids().size() == grids.size());
    REQUIRE(listed.size() == grids.size());
    for (std::size_t i = 0; i < grids.size(); ++i) {
        const VdbGridInfo& g = decoder.grids()[i];
        INFO("grid " << i << " '" << g.name << "'");
        CHECK(g.name == grids[i]->getName());
        CHECK(g.name == listed[i]);
        CHECK(g.value_type == grids[i]->valueType());
        CHECK_FALSE(g.half);
        compare_metadata(g.metadata, *grids[i]);
        if (g.value_type != "float" && g.value_type != "vec3s") {
            CHECK_THROWS_AS(decoder.active_box(g), VdbUnsupported);
            float dst[8] = {};
            CHECK_THROWS_AS(decoder.fill(g, {0, 0, 0}, {2, 2, 2}, dst, 1, 0, 1.0f), VdbUnsupported);
        }
    }
    // Sorted by name, duplicates in file order; find() picks the first, as readGrid does.
    CHECK(listed == std::vector<std::string>{"a_mask", "b_bool", "c_int32", "d_double", "density",
                                             "density", "temperature", "velocity"});
    REQUIRE(decoder.find("density") == &decoder.grids()[4]);
    CHECK(decoder.find("nothing") == nullptr);
    compare_float(decoder, decoder.grids()[4], *openvdb::gridPtrCast<openvdb::FloatGrid>(grids[4]));
    compare_float(decoder, decoder.grids()[5], *openvdb::gridPtrCast<openvdb::FloatGrid>(grids[5]));
    CHECK(decoder.active_box(decoder.grids()[4]).min == std::array<int, 3>{-5, 0, 5});
    CHECK(decoder.active_box(decoder.grids()[5]).min == std::array<int, 3>{9, 9, 9});
    // An empty grid: an empty box, and only the background.
    const VdbGridInfo* v = decoder.find("velocity");
    REQUIRE(v);
    CHECK(decoder.active_box(*v).empty());
    compare_grid(decoder, *v, *openvdb::gridPtrCast<openvdb::Vec3SGrid>(grids[7]));
}

TEST_CASE("vdb decoder: every linear transform, axis-aligned or rotated",
          "[vdb_decoder]") {
    using namespace openvdb::math;
    const auto dir = scratch("transforms");
    const auto path = dir / "maps.vdb";
    auto uniform = Transform::createLinearTransform(0.25);
    auto uniform_translate = Transform::createLinearTransform(0.5);
    uniform_translate->postTranslate(Vec3d(1.0, -2.0, 3.5));
    auto scale_translate = Transform::Ptr(new Transform(
        MapBase::Ptr(new ScaleTranslateMap(Vec3d(0.1, 0.2, 0.4), Vec3d(-1.0, 0.5, 2.0)))));
    auto scale = Transform::Ptr(new Transform(MapBase::Ptr(new ScaleMap(Vec3d(1.0, 2.0, 3.0)))));
    auto rotated = Transform::createLinearTransform(0.5);
    rotated->preRotate(0.3, Y_AXIS);
    const std::pair<const char*, Transform::Ptr> maps[] = {
        {"m_uniform", uniform},
        {"m_uniform_translate", uniform_translate},
        {"m_scale_translate", scale_translate},
        {"m_scale", scale},
        {"m_rotated", rotated}};
    openvdb::GridPtrVec grids;
    for (const auto& [name, xform] : maps) grids.push_back(on_transform(name, xform));
    write_vdb(path, grids, openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK);

    const VdbDecoder decoder(path.string());
    const auto read = read_back(path);
    const std::set<std::string> types_seen = [&] {
        std::set<std::string> t;
        for (const auto& g : read) t.insert(g->transform().mapType());
        return t;
    }();
    // The files hold the map types meant.
    CHECK(types_seen == std::set<std::string>{"UniformScaleMap", "UniformScaleTranslateMap",
                                              "ScaleTranslateMap", "ScaleMap", "AffineMap"});
    for (std::size_t i = 0; i < read.size(); ++i) {
        const VdbGridInfo& g = decoder.grids()[i];
        INFO("grid '" << g.name << "' " << read[i]->transform().mapType());
        REQUIRE(g.name == read[i]->getName());
        const auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(read[i]);
        // world = M·index + t (index_to_world) for every map, rotated included.
        for (const Vec3d ijk : {Vec3d(0, 0, 0), Vec3d(1, 1, 1), Vec3d(-7, 3, 12)}) {
            const Vec3d w = grid->transform().indexToWorld(ijk);
            const auto& M = g.index_to_world;
            for (int r = 0; r < 3; ++r)
                CHECK(M[4 * r] * ijk[0] + M[4 * r + 1] * ijk[1] + M[4 * r + 2] * ijk[2] + M[4 * r + 3] ==
                      Approx(w[r]).margin(1e-14));
        }
        CHECK(g.axis_aligned == (g.name != "m_rotated"));
        if (g.name == "m_rotated") {
            // Its values are read in index space as any grid's.
            compare_grid(decoder, g, *grid);
            continue;
        }
        // world = world_origin_m + index ⊙ voxel_size_m at a few index points.
        for (const Vec3d ijk : {Vec3d(0, 0, 0), Vec3d(1, 1, 1), Vec3d(-7, 3, 12)}) {
            const Vec3d w = grid->transform().indexToWorld(ijk);
            for (int a = 0; a < 3; ++a)
                CHECK(g.world_origin_m[a] + ijk[a] * g.voxel_size_m[a] ==
                      Approx(w[a]).epsilon(1e-14));
        }
        compare_float(decoder, g, *grid);
    }

    // An AffineMap without rotation (OpenVDB simplifies such maps when it builds them,
    // other writers keep them): patched into the rotated grid's matrix.
    const double m[16] = {0.25, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 2.0, 0, 1.0, -2.0, 3.0, 1};
    patch_affine(path, m);
    const VdbDecoder patched(path.string());
    const auto reread = read_back(path);
    const VdbGridInfo* g = patched.find("m_rotated");
    REQUIRE(g);
    CHECK(g->voxel_size_m == std::array<double, 3>{0.25, 0.5, 2.0});
    CHECK(g->world_origin_m == std::array<double, 3>{1.0, -2.0, 3.0});
    const auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(*std::find_if(
        reread.begin(), reread.end(), [](const auto& r) { return r->getName() == "m_rotated"; }));
    const Vec3d w = grid->transform().indexToWorld(Vec3d(3, 4, 5));
    CHECK(w == Vec3d(1.75, 0.0, 13.0));
    compare_float(patched, *g, *grid);
}

TEST_CASE("vdb decoder: a TranslationMap transform", "[vdb_decoder]") {
    // OpenVDB's Transform turns a TranslationMap into a UniformScaleTranslateMap, so the
    // file is made by splicing one into a single-grid file of unit voxels.
    using namespace openvdb::math;
    const auto dir = scratch("translation");
    const auto path = dir / "translation.vdb";
    auto xform = Transform::createLinearTransform(1.0);
    xform->postTranslate(Vec3d(4.0, -5.0, 6.5));
    write_vdb(path, {on_transform("moved", xform)},
              openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK);
    REQUIRE(read_back(path).at(0)->transform().mapType() == "UniformScaleTranslateMap");
    const std::string bytes = file_bytes(path);
    const std::string old_map = "UniformScaleTranslateMap", new_map = "TranslationMap";
    const std::size_t at = bytes.find(old_map);
    REQUIRE(at != std::string::npos);
    const std::uint32_t length = std::uint32_t(new_map.size());
    // Old map data: translation, scale and four derived vectors (6 Vec3d); new: translation.
    std::string spliced =
        bytes.substr(0, at - 4) + std::string(reinterpret_cast<const char*>(&length), 4) + new_map +
        bytes.substr(at + old_map.size(), 24) + bytes.substr(at + old_map.size() + 6 * 24);
    const std::int64_t delta = std::int64_t(bytes.size() - spliced.size());
    // The grid descriptor's block and end offsets lie before the map and follow it.
    const std::int64_t old_end = std::int64_t(bytes.size()), new_end = old_end - delta;
    const std::size_t end_at =
        spliced.find(std::string(reinterpret_cast<const char*>(&old_end), 8));
    REQUIRE(end_at < at);
    std::int64_t block;
    std::memcpy(&block, &spliced[end_at - 8], 8);
    block -= delta;
    std::memcpy(&spliced[end_at - 8], &block, 8);
    std::memcpy(&spliced[end_at], &new_end, 8);
    std::ofstream(path, std::ios::binary | std::ios::trunc)
        .write(spliced.data(), std::streamsize(spliced.size()));

    const auto read = read_back(path);
    REQUIRE(read.at(0)->transform().mapType() == "TranslationMap");
    const VdbDecoder decoder(path.string());
    const VdbGridInfo& g = decoder.grids().at(0);
    CHECK(g.voxel_size_m == std::array<double, 3>{1.0, 1.0, 1.0});
    CHECK(g.world_origin_m == std::array<double, 3>{4.0, -5.0, 6.5});
    compare_float(decoder, g, *openvdb::gridPtrCast<openvdb::FloatGrid>(read[0]));
}

TEST_CASE("vdb decoder: instance grids read their parent's tree", "[vdb_decoder]") {
    const auto dir = scratch("instance");
    const auto path = dir / "instance.vdb";
    auto parent = make_float_grid(2.0f);
    parent->setName("parent");
    auto instance = parent->copy();  // shares the tree: written as an instance
    instance->setName("an_instance");
    instance->setTransform(openvdb::math::Transform::createLinearTransform(0.125));
    write_vdb(path, {parent, instance},
              openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK);
    const VdbDecoder decoder(path.string());
    const auto read = read_back(path);
    REQUIRE(decoder.grids().size() == 2);
    const VdbGridInfo& g = decoder.grids()[0];
    REQUIRE(g.name == "an_instance");
    CHECK(g.voxel_size_m == std::array<double, 3>{0.125, 0.125, 0.125});
    compare_float(decoder, g, *openvdb::gridPtrCast<openvdb::FloatGrid>(read[0]));
    compare_float(decoder, decoder.grids()[1], *openvdb::gridPtrCast<openvdb::FloatGrid>(read[1]));
}
