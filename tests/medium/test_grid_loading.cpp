// Loading for rendering: reading only the grids a medium needs (straight from the
// mapped file), and the dense lattice filled from them, checked voxel by voxel against
// OpenVDB's own reader and accessor.
#include "pyre/openvdb/grid_io.hpp"
#include "pyre/medium/grid_medium.hpp"
#include "support/scratch_dir.hpp"

#include <catch2/catch.hpp>

#include <openvdb/io/File.h>
#include <openvdb/io/Stream.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

using namespace pyre;
namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) {
    return test::scratch_dir("loading_" + name);
}

openvdb::math::Transform::Ptr xform(double h) {
    return openvdb::math::Transform::createLinearTransform(h);
}

// Bitwise equality of two values of any trivially copyable type.
template <typename T>
bool same_bits(const T& a, const T& b) {
    return std::memcmp(&a, &b, sizeof(T)) == 0;
}

// Same tree structure and the same bits in every leaf value, tile and background.
template <typename GridT>
bool same_tree(const GridT& a, const GridT& b) {
    if (!same_bits(a.background(), b.background()) ||
        a.tree().leafCount() != b.tree().leafCount() ||
        a.activeVoxelCount() != b.activeVoxelCount())
        return false;
    for (auto leaf = a.tree().cbeginLeaf(); leaf; ++leaf) {
        const auto* other = b.tree().probeConstLeaf(leaf->origin());
        if (!other || other->getValueMask() != leaf->getValueMask()) return false;
        for (openvdb::Index i = 0; i < GridT::TreeType::LeafNodeType::SIZE; ++i)
            if (!same_bits(leaf->getValue(i), other->getValue(i))) return false;
    }
    auto ta = a.tree().cbeginValueAll(), tb = b.tree().cbeginValueAll();
    ta.setMaxDepth(ta.getLeafDepth() - 1);
    tb.setMaxDepth(tb.getLeafDepth() - 1);
    for (; ta && tb; ++ta, ++tb)
        if (ta.getCoord() != tb.getCoord() || !same_bits(*ta, *tb)) return false;
    return !ta && !tb;
}

// A file with more grids than a render needs, one of them instanced, and a tile.
struct FireFile {
    std::string path;
    openvdb::FloatGrid::Ptr density, temperature;
    openvdb::Vec3SGrid::Ptr emission, vel;
};

FireFile write_fire_file(const fs::path& dir) {
    FireFile f;
    f.density = openvdb::FloatGrid::create(0.0f);
    f.density->setName("density");
    f.temperature = openvdb::FloatGrid::create(300.0f);
    f.temperature->setName("temperature");
    f.emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    f.emission->setName("emission");
    f.vel = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    f.vel->setName("vel");
    for (auto* g : std::initializer_list<openvdb::GridBase*>{f.density.get(), f.temperature.get(),
                                                             f.emission.get(), f.vel.get()})
        g->setTransform(xform(0.05));
    auto d = f.density->getAccessor();
    auto t = f.temperature->getAccessor();
    auto e = f.emission->getAccessor();
    auto v = f.vel->getAccessor();
    for (int z = -5; z < 27; ++z)
        for (int y = 0; y < 30; ++y)
            for (int x = 3; x < 21; ++x) {
                const openvdb::Coord c(x, y, z);
                const float s =
                    std::sin(0.3f * float(x)) * std::cos(0.2f * float(y)) + 0.01f * float(z);
                d.setValue(c, 1.5f + s);  // > 0: negative densities are refused (exit 5)
                t.setValue(c, 900.0f + 400.0f * s);
                e.setValue(c, openvdb::Vec3s(2.0f + s, 1.0f + 0.5f * s, 0.25f));
                v.setValue(c, openvdb::Vec3s(s, -s, 0.5f));
            }
    // An inactive leaf value inside the box (the samplers read inactive values too).
    d.setValueOff(openvdb::Coord(10, 10, 10), 7.0f);
    // A constant tile one level above the leaves.
    f.density->tree().fill(openvdb::CoordBBox(openvdb::Coord(32, 0, 0), openvdb::Coord(39, 7, 7)),
                           0.5f);
    f.emission->tree().fill(openvdb::CoordBBox(openvdb::Coord(32, 0, 0), openvdb::Coord(39, 7, 7)),
                            openvdb::Vec3s(0.125f, 0.25f, 0.5f));
    auto velocity = f.vel->copyGrid();  // shares vel's tree: written as an instance
    velocity->setName("velocity");
    openvdb::MetaMap meta;
    meta.insertMeta("pyre:sigma_a_per_density", openvdb::FloatMetadata(2.5f));
    f.path = (dir / "fire.vdb").string();
    write_vdb_atomic(f.path, {f.temperature, f.vel, f.emission, f.density, velocity}, meta);
    return f;
}
}  // namespace

TEST_CASE("selected grids read back bit for bit and every grid is still listed", "[grid_io]") {
    initialize_vdb();
    const FireFile f = write_fire_file(scratch("select"));

    const VdbFile all = read_vdb(f.path);
    REQUIRE(all.grids.size() == 5);
    VdbReadOptions options;
    options.select = [](const std::vector<std::string>&) {
        return std::vector<std::string>{"emission", "density", "not-in-the-file"};
    };
    const VdbFile some = read_vdb(f.path, options);
    REQUIRE(some.grids.size() == 2);
    CHECK(some.find("temperature") == nullptr);
    CHECK(some.has_grid("temperature"));
    CHECK_FALSE(some.has_grid("not-in-the-file"));
    // Messages list the whole file, in io::File's order.
    CHECK(some.describe_grids() == all.describe_grids());
    CHECK(some.describe_grids() ==
          "density (float), emission (vec3s), temperature (float), vel (vec3s), velocity (vec3s)");
    CHECK(some.metadata->metaValue<float>("pyre:sigma_a_per_density") == 2.5f);

    // The same trees as OpenVDB's own reader.
    openvdb::io::File reference(f.path);
    reference.open(false);
    for (const std::string name : {"density", "emission"}) {
        INFO("grid " << name);
        const auto ours = some.find(name);
        const auto theirs = reference.readGrid(name);
        REQUIRE(ours);
        CHECK(ours->transform() == theirs->transform());
        CHECK(ours->getGridClass() == theirs->getGridClass());
    }
    CHECK(same_tree(*require_float_grid(some, "density"),
                    *openvdb::gridPtrCast<openvdb::FloatGrid>(reference.readGrid("density"))));
    CHECK(same_tree(*require_vec3_grid(some, "emission"),
                    *openvdb::gridPtrCast<openvdb::Vec3SGrid>(reference.readGrid("emission"))));
    CHECK(same_tree(*require_float_grid(all, "temperature"),
                    *openvdb::gridPtrCast<openvdb::FloatGrid>(reference.readGrid("temperature"))));

    // An instanced grid alone brings its parent's tree.
    options.select = [](const std::vector<std::string>&) {
        return std::vector<std::string>{"velocity"};
    };
    const VdbFile alias = read_vdb(f.path, options);
    REQUIRE(alias.grids.size() == 1);
    CHECK(same_tree(*require_vec3_grid(alias, "velocity"), *f.vel));

    // Huge-page heap memory changes where the trees live, not what they hold.
    options.select = {};
    options.huge_page_heap = true;
    const VdbFile huge = read_vdb(f.path, options);
    REQUIRE(huge.grids.size() == 5);
    CHECK(same_tree(*require_float_grid(huge, "density"), *require_float_grid(all, "density")));
    CHECK(same_tree(*require_vec3_grid(huge, "vel"), *f.vel));
}

TEST_CASE("grids_needed names the density and the emission source", "[render][medium]") {
    const std::vector<std::string> file{"density", "emission", "flame", "temperature", "vel"};
    MediumOptions rgb;
    CHECK(GridMedium::grids_needed(rgb, file) == std::vector<std::string>{"density", "emission"});
    MediumOptions spectral;
    spectral.mode = MediumMode::Spectral;
    spectral.bands.count = 2;
    CHECK(GridMedium::grids_needed(spectral, file) ==
          std::vector<std::string>{"density", "temperature"});
    std::vector<std::string> baked = file;
    for (const auto& band : spectral.bands.grid_names()) baked.push_back(band);
    std::vector<std::string> expected{"density"};
    for (const auto& band : spectral.bands.grid_names()) expected.push_back(band);
    CHECK(GridMedium::grids_needed(spectral, baked) == expected);
}

TEST_CASE("the dense lattice holds each grid's value at every voxel, bit for bit",
          "[render][medium]") {
    initialize_vdb();
    const FireFile f = write_fire_file(scratch("lattice"));
    const GridMedium m = GridMedium::load(f.path, MediumOptions{});
    const DenseLattice& L = m.lattice();
    REQUIRE(L.channel_count == 4);
    // The union of the active boxes: x 3..39, y 0..29, z -5..26.
    CHECK(L.nx == 37);
    CHECK(L.ny == 30);
    CHECK(L.nz == 32);
    const openvdb::Coord lo(3, 0, -5);
    const float k_sigma = 2.5f;
    auto d = f.density->getConstAccessor();
    auto e = f.emission->getConstAccessor();
    long mismatches = 0;
    for (int z = 0; z < L.nz; ++z)
        for (int y = 0; y < L.ny; ++y)
            for (int x = 0; x < L.nx; ++x) {
                const openvdb::Coord c = lo + openvdb::Coord(x, y, z);
                const float* v = L.voxel(x, y, z);
                const openvdb::Vec3s emission = e.getValue(c);
                const float expected[4] = {d.getValue(c) * k_sigma, emission.x(), emission.y(),
                                           emission.z()};
                if (std::memcmp(v, expected, sizeof expected) != 0) ++mismatches;
            }
    CHECK(mismatches == 0);
    CHECK(L.voxel(10 - 3, 10, 10 + 5)[0] == 7.0f * k_sigma);  // the inactive leaf value
    CHECK(L.voxel(35 - 3, 3, 3 + 5)[0] == 0.5f * k_sigma);    // the tile

    // A non-zero background is written where the trees have nothing.
    MediumOptions spectral;
    spectral.mode = MediumMode::Spectral;
    spectral.bands.count = 2;
    auto hot = openvdb::FloatGrid::create(1500.0f);
    hot->setName("temperature");
    hot->setTransform(xform(0.05));
    hot->tree().setValue(openvdb::Coord(0, 0, 0), 1000.0f);
    hot->tree().setValue(openvdb::Coord(20, 0, 0), 1000.0f);
    auto density = openvdb::FloatGrid::create(1.0f);
    density->setName("density");
    density->setTransform(xform(0.05));
    density->tree().setValue(openvdb::Coord(0, 0, 0), 2.0f);
    const std::string path = (scratch("background") / "bg.vdb").string();
    write_vdb_atomic(path, {hot, density}, openvdb::MetaMap());
    const GridMedium s = GridMedium::load(path, spectral);
    REQUIRE(s.lattice().nx == 21);
    // Voxel 12 lies in no leaf of either tree: σa = background density 1, and it emits
    // at the background temperature like its neighbour inside the density's leaf.
    CHECK(s.lattice().voxel(12, 0, 0)[0] == 1.0f);
    CHECK(s.lattice().voxel(0, 0, 0)[0] == 2.0f);
    CHECK(s.lattice().voxel(12, 0, 0)[1] > 0.0f);
    CHECK(s.lattice().voxel(12, 0, 0)[1] == s.lattice().voxel(5, 0, 0)[1]);
}

TEST_CASE("brick maxima cover each brick's trilinear support exactly", "[render][medium]") {
    // Odd sizes (partial bricks at the ends), signed σa, a NaN, sparse emission.
    DenseLattice L;
    L.nx = 19;
    L.ny = 9;
    L.nz = 17;
    L.channel_count = 4;
    L.voxel_size_m = 0.1;
    L.data.assign(std::size_t(L.nx) * L.ny * L.nz * 4, 0.0f);
    unsigned state = 12345u;
    const auto next = [&] {
        state = state * 1664525u + 1013904223u;
        return float(state >> 8) / float(1u << 24);
    };
    for (std::size_t v = 0; v < L.data.size() / 4; ++v) {
        const float u = next();
        L.data[v * 4] = u < 0.6f ? 0.0f : (u - 0.8f) * 10.0f;
        if (next() < 0.05f) L.data[v * 4 + 1 + (v % 3)] = next();
    }
    L.data[L.voxel_index(5, 4, 3) * 4] = std::nanf("");
    const DenseLattice copy = L;
    const GridMedium m = GridMedium::from_lattice(
        std::move(L), {"sigma_a", "emission.r", "emission.g", "emission.b"});
    const BrickMap& M = m.bricks();
    constexpr int B = BrickMap::brick_voxels;
    REQUIRE(M.bx == 3);
    REQUIRE(M.by == 2);
    REQUIRE(M.bz == 3);
    for (int bz = 0; bz < M.bz; ++bz)
        for (int by = 0; by < M.by; ++by)
            for (int bx = 0; bx < M.bx; ++bx) {
                float smax = 0.0f;
                bool emits = false;
                for (int z = std::max(0, bz * B - 1); z <= std::min(copy.nz - 1, bz * B + B); ++z)
                    for (int y = std::max(0, by * B - 1); y <= std::min(copy.ny - 1, by * B + B);
                         ++y)
                        for (int x = std::max(0, bx * B - 1);
                             x <= std::min(copy.nx - 1, bx * B + B); ++x) {
                            const float* v = copy.voxel(x, y, z);
                            smax = std::max(smax, std::abs(v[0]));
                            for (int c = 1; c < 4; ++c) emits = emits || v[c] != 0.0f;
                        }
                INFO("brick " << bx << "," << by << "," << bz);
                CHECK(same_bits(M.max_sigma_a[M.index(bx, by, bz)], smax));
                CHECK(M.emits[M.index(bx, by, bz)] == (emits ? 1 : 0));
            }
}

TEST_CASE("files without grid offsets (written as a stream) are read and selected too",
          "[grid_io]") {
    initialize_vdb();
    const fs::path dir = scratch("stream");
    auto t = openvdb::FloatGrid::create(0.0f);
    t->setName("temperature");
    t->tree().setValue(openvdb::Coord(1, 2, 3), 1200.0f);
    auto d = openvdb::FloatGrid::create(0.0f);
    d->setName("density");
    d->tree().setValue(openvdb::Coord(1, 2, 3), 0.5f);
    const std::string path = (dir / "stream.vdb").string();
    {
        std::ofstream os(path, std::ios::binary);
        openvdb::io::Stream(os).write({t, d});
    }
    VdbReadOptions options;
    options.select = [](const std::vector<std::string>&) {
        return std::vector<std::string>{"density"};
    };
    // pyre's decoder does not read a stream's grids: refused by default (what `pyre
    // bake` reads), read through OpenVDB by the render medium's fallback.
    CHECK_THROWS_WITH(read_vdb(path, options),
                      Catch::Contains("stream.vdb: cannot be read by pyre's VDB reader: a file written to a stream"));
    options.through_openvdb = true;
    const VdbFile file = read_vdb(path, options);
    REQUIRE(file.grids.size() == 1);
    CHECK(require_float_grid(file, "density")->tree().getValue(openvdb::Coord(1, 2, 3)) == 0.5f);
    CHECK(file.describe_grids() == "temperature (float), density (float)");  // file order
}

TEST_CASE("read_vdb keeps every metadata type and any linear map and half-float storage as io::File reads them",
          "[grid_io]") {
    initialize_vdb();
    const fs::path dir = scratch("metadata_types");
    auto density = openvdb::FloatGrid::create(0.25f);
    density->setName("density");
    auto rotated = openvdb::math::Transform::createLinearTransform(0.05);
    rotated->preRotate(0.4, openvdb::math::Z_AXIS);
    rotated->preScale(openvdb::Vec3d(1.0, 2.0, 0.5));
    rotated->postTranslate(openvdb::Vec3d(0.1, -0.3, 2.0));
    density->setTransform(rotated);
    density->setGridClass(openvdb::GRID_FOG_VOLUME);
    density->setSaveFloatAsHalf(true);
    for (int i = 0; i < 12; ++i) density->tree().setValue(openvdb::Coord(i, 2 * i, -i), 0.5f * float(i));
    auto emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    emission->setName("emission");
    emission->tree().setValue(openvdb::Coord(1, 2, 3), openvdb::Vec3s(1.0f, 2.0f, 3.0f));
    density->insertMeta("a_vec3i", openvdb::Vec3IMetadata(openvdb::Vec3i(1, -2, 3)));
    density->insertMeta("a_mat4d", openvdb::Mat4DMetadata(rotated->baseMap()->getAffineMap()->getMat4()));
    density->insertMeta("a_bool", openvdb::BoolMetadata(true));
    openvdb::MetaMap meta;
    meta.insertMeta("a_vec2s", openvdb::Vec2SMetadata(openvdb::Vec2s(0.5f, 4.0f)));
    meta.insertMeta("a_string", openvdb::StringMetadata("fire"));
    meta.insertMeta("a_double", openvdb::DoubleMetadata(1.0 / 3.0));
    openvdb::UnknownMetadata unknown("some_tool_type");
    unknown.setValue({1, 2, 3, 4, 5});
    meta.insertMeta("an_unknown", unknown);
    const std::string path = (dir / "typed.vdb").string();
    write_vdb_atomic(path, {density, emission}, meta);

    const VdbFile ours = read_vdb(path);
    openvdb::io::File reference(path);
    reference.open(false);
    const openvdb::MetaMap::Ptr file_meta = reference.getMetadata();
    // File metadata: every entry, its type and its value.
    REQUIRE(ours.metadata->metaCount() == file_meta->metaCount());
    for (auto it = file_meta->beginMeta(); it != file_meta->endMeta(); ++it) {
        INFO("file metadata " << it->first);
        const auto mine = (*ours.metadata)[it->first];
        REQUIRE(mine);
        CHECK(mine->typeName() == it->second->typeName());
        CHECK(mine->str() == it->second->str());
    }
    const auto unknown_back = std::dynamic_pointer_cast<openvdb::UnknownMetadata>((*ours.metadata)["an_unknown"]);
    REQUIRE(unknown_back);
    CHECK(unknown_back->value() == openvdb::UnknownMetadata::ByteVec{1, 2, 3, 4, 5});
    // Grid metadata, the map and the storage.
    const auto theirs = openvdb::gridPtrCast<openvdb::FloatGrid>(reference.readGrid("density"));
    const auto mine = require_float_grid(ours, "density");
    for (auto it = theirs->beginMeta(); it != theirs->endMeta(); ++it) {
        INFO("grid metadata " << it->first);
        const auto m = (*mine)[it->first];
        REQUIRE(m);
        CHECK(m->typeName() == it->second->typeName());
        CHECK(m->str() == it->second->str());
    }
    CHECK(mine->transform() == theirs->transform());
    CHECK(mine->getGridClass() == openvdb::GRID_FOG_VOLUME);
    CHECK(mine->saveFloatAsHalf());
    CHECK(same_tree(*mine, *theirs));
    CHECK(same_tree(*require_vec3_grid(ours, "emission"),
                    *openvdb::gridPtrCast<openvdb::Vec3SGrid>(reference.readGrid("emission"))));
    // Written back and read again: the same again (what a bake keeps).
    const std::string copy = (dir / "copy.vdb").string();
    write_vdb_atomic(copy, openvdb::GridCPtrVec(ours.grids.begin(), ours.grids.end()), *ours.metadata);
    const VdbFile again = read_vdb(copy);
    CHECK(same_tree(*require_float_grid(again, "density"), *theirs));
    CHECK(require_float_grid(again, "density")->transform() == theirs->transform());
    const auto unknown_again = std::dynamic_pointer_cast<openvdb::UnknownMetadata>((*again.metadata)["an_unknown"]);
    REQUIRE(unknown_again);
    CHECK(unknown_again->value() == unknown_back->value());
}

TEST_CASE("read_vdb without a selection keeps grids that share a name", "[grid_io]") {
    // OpenVDB allows two grids of one name (it writes the second with a unique-name
    // suffix); a bake keeps both.
    initialize_vdb();
    const fs::path dir = scratch("duplicate_names");
    auto a = openvdb::FloatGrid::create(0.0f);
    a->setName("density");
    a->tree().setValue(openvdb::Coord(1, 2, 3), 1.0f);
    auto b = openvdb::FloatGrid::create(0.0f);
    b->setName("density");
    b->tree().setValue(openvdb::Coord(4, 5, 6), 2.0f);
    const std::string path = (dir / "twice.vdb").string();
    write_vdb_atomic(path, {a, b}, openvdb::MetaMap());
    for (const bool through_openvdb : {false, true}) {
        INFO("through OpenVDB " << through_openvdb);
        VdbReadOptions options;
        options.through_openvdb = through_openvdb;
        const VdbFile file = read_vdb(path, options);
        REQUIRE(file.grids.size() == 2);
        const auto first = openvdb::gridPtrCast<openvdb::FloatGrid>(file.grids[0]);
        const auto second = openvdb::gridPtrCast<openvdb::FloatGrid>(file.grids[1]);
        CHECK(first->tree().getValue(openvdb::Coord(1, 2, 3)) + second->tree().getValue(openvdb::Coord(1, 2, 3)) ==
              1.0f);
        CHECK(first->tree().getValue(openvdb::Coord(4, 5, 6)) + second->tree().getValue(openvdb::Coord(4, 5, 6)) ==
              2.0f);
    }
}
