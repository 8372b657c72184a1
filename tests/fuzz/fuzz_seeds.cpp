// Seed corpus for the VDB decoder harness: small files of every layout the decoder
// reads, written by OpenVDB itself: float and vec3s grids, zip, blosc and uncompressed,
// full and half floats, leaves, tiles at two levels, inactive values, an instanced
// grid. Usage: fuzz_seeds DIR
#include <openvdb/openvdb.h>

#include <cmath>
#include <cstdio>
#include <string>

namespace {

openvdb::GridPtrVec fire_grids(bool half) {
    auto T = openvdb::FloatGrid::create(300.0f);
    T->setName("temperature");
    auto e = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    e->setName("emission");
    auto ta = T->getAccessor();
    auto ea = e->getAccessor();
    for (int z = -3; z < 13; ++z)
        for (int y = 0; y < 20; ++y)
            for (int x = 2; x < 14; ++x) {
                const float s = std::sin(0.4f * float(x)) * std::cos(0.3f * float(y)) + 0.02f * float(z);
                const openvdb::Coord c(x, y, z);
                if ((x + y + z) % 5 == 0) ta.setValueOff(c, 500.0f + s);
                else ta.setValue(c, 1200.0f + 600.0f * s);
                ea.setValue(c, openvdb::Vec3s(1.0f + s, 0.5f * s, 0.25f));
            }
    T->tree().fill(openvdb::CoordBBox(openvdb::Coord(64, 0, 0), openvdb::Coord(71, 7, 7)), 900.0f);
    T->tree().fill(openvdb::CoordBBox(openvdb::Coord(128, 0, 0), openvdb::Coord(255, 127, 127)), 700.0f);
    for (auto* g : {static_cast<openvdb::GridBase*>(T.get()), static_cast<openvdb::GridBase*>(e.get())}) {
        g->setTransform(openvdb::math::Transform::createLinearTransform(0.05));
        g->setSaveFloatAsHalf(half);
    }
    auto shared = T->copyGrid();  // shares T's tree: written as an instance
    shared->setName("temperature_copy");
    return {T, e, shared};
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: fuzz_seeds DIR\n");
        return 2;
    }
    openvdb::initialize();
    const std::string dir = argv[1];
    const struct {
        const char* name;
        std::uint32_t compression;
        bool half;
    } layouts[] = {
        {"blosc", openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK, false},
        {"zip", openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK, false},
        {"none", openvdb::io::COMPRESS_NONE, false},
        {"mask_only", openvdb::io::COMPRESS_ACTIVE_MASK, false},
        {"blosc_half", openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK, true},
        {"zip_half", openvdb::io::COMPRESS_ZIP, true},
    };
    for (const auto& l : layouts) {
        openvdb::io::File file(dir + "/" + l.name + ".vdb");
        file.setCompression(l.compression);
        openvdb::MetaMap meta;
        meta.insertMeta("pyre:sigma_a_per_density", openvdb::DoubleMetadata(2.0));
        meta.insertMeta("pyre:domain_min_m", openvdb::Vec3DMetadata(openvdb::Vec3d(0.0)));
        file.write(fire_grids(l.half), meta);
        file.close();
    }
    return 0;
}
