// pyre's own VDB decoder against OpenVDB: files written by OpenVDB with every
// compression setting and half floats, every active box and voxel compared with what
// OpenVDB itself reads back from the same file; truncated, corrupt and foreign files.
#include "support/vdb_decoder_fixtures.hpp"
#include "io/file_window.hpp"
#include "io/vdb_tree.hpp"

#include <openvdb/io/Stream.h>

#include <random>

using namespace pyre::test::vdb;

namespace {

// The decoder's reading of a file with the float and vec3s grids, against OpenVDB's.
void check_float_and_vec3_file(const fs::path& path, const std::string& compression_name) {
    const VdbDecoder decoder(path.string());
    const auto grids = read_back(path);
    REQUIRE(decoder.grids().size() == 2);
    const auto flame = openvdb::gridPtrCast<openvdb::FloatGrid>(grids[1]);
    const auto emission = openvdb::gridPtrCast<openvdb::Vec3SGrid>(grids[0]);
    REQUIRE(flame);
    REQUIRE(emission);
    const VdbGridInfo* f = decoder.find("flame");
    const VdbGridInfo* e = decoder.find("emission");
    REQUIRE(f);
    REQUIRE(e);
    CHECK(f->value_type == "float");
    CHECK(e->value_type == "vec3s");
    // OpenVDB records the compression it used in each grid's metadata.
    const auto* c = pyre::detail::find_meta(f->metadata, "file_compression");
    REQUIRE(c);
    CHECK(std::get<std::string>(*c) == compression_name);
    compare_float(decoder, *f, *flame);
    compare_grid(decoder, *e, *emission);
    // Boxes across the inactive 128^3 and root tiles, off the active box.
    compare_float_box(decoder, *f, *flame, box_of(Coord(-270, 120, 120), Coord(-250, 135, 136)));
    compare_float_box(decoder, *f, *flame, box_of(Coord(-4106, -5, 4090), Coord(-4090, 5, 4100)));
}

// Decodes every grid of `decoder` completely.
void decode_all_of(const VdbDecoder& decoder) {
    for (const auto& g : decoder.grids()) {
        // At most 64^3 voxels (a corrupt mask or origin can make the box huge).
        const VdbIndexBox b = widened(decoder.active_box(g), 1);
        std::array<int, 3> n;
        for (int a = 0; a < 3; ++a)
            n[a] = int(std::min<std::int64_t>(64, std::int64_t(b.max[a]) - b.min[a] + 1));
        std::vector<float> dst(static_cast<std::size_t>(n[0]) * n[1] * n[2] * 3);
        decoder.fill(g, b.min, n, dst.data(), 3, 0, 1.0f);
    }
}

// Decodes every grid of `path` completely.
void decode_all(const fs::path& path) {
    decode_all_of(VdbDecoder(path.string()));
}

}  // namespace

TEST_CASE("vdb decoder: float and vec3s grids under every compression match OpenVDB bitwise",
          "[vdb_decoder]") {
    const auto dir = scratch("compression");
    const auto flame = make_float_grid(2.0f);
    const auto emission = make_vec3_grid(openvdb::Vec3s(0.5f, -1.0f, 0.0f));
    // The leaves were built so that every metadata case occurs.
    CHECK(leaf_metadata_cases(*flame) == std::set<int>{0, 1, 2, 3, 4, 5, 6});
    using namespace openvdb::io;
    const std::pair<std::uint32_t, const char*> settings[] = {
        {COMPRESS_NONE, "none"},   {COMPRESS_ACTIVE_MASK, "active values"},
        {COMPRESS_ZIP, "zip"},     {COMPRESS_ZIP | COMPRESS_ACTIVE_MASK, "zip + active values"},
        {COMPRESS_BLOSC, "blosc"}, {COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK, "blosc + active values"},
    };
    for (const auto& [flags, name] : settings) {
        INFO("compression " << name);
        const auto path = dir / ("c" + std::to_string(flags) + ".vdb");
        write_vdb(path, {flame, emission}, flags);
        check_float_and_vec3_file(path, name);
    }
}

TEST_CASE("vdb decoder: half-float grids match what OpenVDB reads back", "[vdb_decoder]") {
    const auto dir = scratch("half");
    const auto flame = make_float_grid(2.0f);
    const auto emission = make_vec3_grid(openvdb::Vec3s(0.5f, -1.0f, 0.0f));
    // Values that half rounds, flushes to subnormals and overflows to infinity.
    auto acc = flame->getAccessor();
    acc.setValueOn(Coord(-40, -40, -40), 1.0f / 3.0f);
    acc.setValueOn(Coord(-40, -40, -39), 3e-6f);
    acc.setValueOn(Coord(-40, -40, -38), 1e6f);
    acc.setValueOn(Coord(-40, -40, -37), -6.1e-5f);
    flame->setSaveFloatAsHalf(true);
    emission->setSaveFloatAsHalf(true);
    using namespace openvdb::io;
    for (const auto& [flags, name] :
         {std::pair<std::uint32_t, const char*>{COMPRESS_NONE, "none"},
          {COMPRESS_ZIP | COMPRESS_ACTIVE_MASK, "zip + active values"},
          {COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK, "blosc + active values"}}) {
        INFO("compression " << name);
        const auto path = dir / ("h" + std::to_string(flags) + ".vdb");
        write_vdb(path, {flame, emission}, flags);
        const VdbDecoder decoder(path.string());
        CHECK(decoder.find("flame")->half);
        CHECK(decoder.find("emission")->half);
        check_float_and_vec3_file(path, name);
    }
}

TEST_CASE("vdb decoder: half_to_float is exact for every half", "[vdb_decoder]") {
    // OpenVDB's math::half converts the same 65536 bit patterns.
    std::size_t mismatches = 0;
    for (std::uint32_t h = 0; h < 65536; ++h) {
        openvdb::math::half x;
        x.setBits(static_cast<unsigned short>(h));
        const float want = float(x);
        mismatches += bits_of(pyre::detail::half_to_float(std::uint16_t(h))) != bits_of(want);
    }
    CHECK(mismatches == 0);
}

TEST_CASE("vdb decoder: a zero background is not written, stride and offset place values",
          "[vdb_decoder]") {
    const auto dir = scratch("zero_bg");
    const auto path = dir / "zero.vdb";
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setName("density");
    grid->tree().setValueOn(Coord(3, 3, 3), 0.75f);         // a leaf at (0, 0, 0)
    grid->tree().setValueOff(Coord(3, 3, 4), 0.0f);         // a zero in that leaf: written
    grid->tree().addTile(1, Coord(8, 0, 0), 0.0f, true);    // a zero tile: not written
    grid->tree().addTile(1, Coord(16, 0, 0), 0.5f, false);  // an inactive tile: written
    write_vdb(path, {grid}, openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK);
    const VdbDecoder decoder(path.string());
    const VdbGridInfo& g = decoder.grids().at(0);
    constexpr std::size_t stride = 4, offset = 2;
    const std::array<int, 3> lo{-2, -2, -2}, n{30, 12, 12};
    std::vector<float> dst(static_cast<std::size_t>(n[0]) * n[1] * n[2] * stride, 9.0f);
    decoder.fill(g, lo, n, dst.data(), stride, offset, 2.0f);
    const auto at = [&](int x, int y, int z, std::size_t s) {
        return dst[((std::size_t(z - lo[2]) * n[1] + (y - lo[1])) * n[0] + (x - lo[0])) * stride +
                   s];
    };
    CHECK(at(3, 3, 3, offset) == 1.5f);
    CHECK(at(3, 3, 4, offset) == 0.0f);  // leaf voxels are always written
    CHECK(at(0, 7, 7, offset) == 0.0f);
    CHECK(at(-1, 0, 0, offset) == 9.0f);  // no node: untouched
    CHECK(at(10, 2, 2, offset) == 9.0f);  // +0 tile: untouched
    CHECK(at(17, 2, 2, offset) == 1.0f);
    for (std::size_t s : {std::size_t(0), std::size_t(1), std::size_t(3)})
        CHECK(at(3, 3, 3, s) == 9.0f);  // the other slots of the stride
    compare_float(decoder, g, *openvdb::gridPtrCast<openvdb::FloatGrid>(read_back(path).at(0)));
}

TEST_CASE("vdb decoder: truncated and corrupt files give std::runtime_error", "[vdb_decoder]") {
    const auto dir = scratch("truncated");
    const auto good = dir / "good.vdb";
    auto flame = make_float_grid(2.0f);
    flame->tree().addTile(3, Coord(-8192, 0, 0), 2.0f, false);  // keep the box small
    flame->tree().addTile(2, Coord(-384, 0, 0), 2.0f, false);
    auto emission = make_vec3_grid(openvdb::Vec3s(0.5f, -1.0f, 0.0f));
    openvdb::MetaMap meta;
    add_meta(meta, "file");
    for (const std::uint32_t flags :
         std::vector<std::uint32_t>{openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK,
                                    openvdb::io::COMPRESS_ZIP, openvdb::io::COMPRESS_NONE}) {
        INFO("compression " << flags);
        write_vdb(good, {flame, emission}, flags, meta);
        REQUIRE_NOTHROW(decode_all(good));
        const std::string bytes = file_bytes(good);
        // Every grid's every byte is read, so every cut must be reported.
        std::vector<std::size_t> cuts;
        for (std::size_t k = 1; k < 64; ++k) cuts.push_back(bytes.size() * k / 64);
        for (std::size_t k = 1; k <= 16; ++k) cuts.push_back(bytes.size() - k);
        for (std::size_t k = 1; k <= 16; ++k) cuts.push_back(k * 7);
        const auto cut = dir / "cut.vdb";
        for (const std::size_t size : cuts) {
            INFO("cut at " << size << " of " << bytes.size() << " bytes");
            std::ofstream(cut, std::ios::binary | std::ios::trunc)
                .write(bytes.data(), std::streamsize(size));
            try {
                decode_all(cut);
                FAIL_CHECK("no error");
            } catch (const VdbUnsupported& e) {
                FAIL_CHECK("VdbUnsupported: " << e.what());
            } catch (const std::runtime_error& e) {
                const std::string why = e.what();
                CHECK((why.find("truncated") != std::string::npos ||
                       why.find("corrupt") != std::string::npos));
            }
        }
        // Overwritten bytes: an error or (where the bytes were values) a result, never
        // a crash or an over-read.
        std::mt19937 rng(flags);
        for (int trial = 0; trial < 60; ++trial) {
            std::string bad = bytes;
            const std::size_t at = rng() % bad.size();
            for (std::size_t k = at; k < std::min(bad.size(), at + 1 + rng() % 16); ++k)
                bad[k] = char(rng());
            std::ofstream(cut, std::ios::binary | std::ios::trunc)
                .write(bad.data(), std::streamsize(bad.size()));
            try {
                decode_all(cut);
            } catch (const std::runtime_error&) {
            } catch (const std::bad_alloc&) {
                FAIL_CHECK("allocation failure at byte " << at);
            }
        }
    }
    const auto truncated = dir / "cut.vdb";
    std::string bytes = file_bytes(good);
    bytes.resize(bytes.size() - 5);
    std::ofstream(truncated, std::ios::binary | std::ios::trunc)
        .write(bytes.data(), std::streamsize(bytes.size()));
    CHECK_THROWS_WITH(decode_all(truncated),
                      Catch::Contains("truncated: grid 'emission' ends at byte"));

    // Cut inside the last grid's tree, with its descriptor's end offset moved to the
    // cut: the tree reader itself must notice.
    const std::string whole = file_bytes(good);
    const std::int64_t old_end = std::int64_t(whole.size());
    const std::size_t end_at = whole.find(std::string(reinterpret_cast<const char*>(&old_end), 8));
    REQUIRE(end_at != std::string::npos);
    for (int k = 1; k <= 24; ++k) {
        const std::int64_t size = old_end - std::int64_t(k) * old_end / 100;
        INFO("cut at " << size << " of " << old_end << " bytes, end offset moved");
        std::string cut = whole.substr(0, std::size_t(size));
        std::memcpy(&cut[end_at], &size, 8);
        std::ofstream(truncated, std::ios::binary | std::ios::trunc)
            .write(cut.data(), std::streamsize(cut.size()));
        CHECK_THROWS_WITH(decode_all(truncated), Catch::Contains("truncated in grid 'emission'"));
    }
}

TEST_CASE("vdb decoder: non-VDB and stream-written files", "[vdb_decoder]") {
    const auto dir = scratch("other");
    const auto text = dir / "notes.vdb";
    std::ofstream(text) << "these are not the voxels you are looking for\n";
    try {
        VdbDecoder d(text.string());
        FAIL("no error");
    } catch (const VdbUnsupported&) {
        FAIL("VdbUnsupported for a file that is not VDB");
    } catch (const std::runtime_error& e) {
        CHECK_THAT(e.what(), Catch::Contains("not a VDB file"));
    }
    const auto streamed = dir / "streamed.vdb";
    {
        std::ofstream os(streamed, std::ios::binary);
        openvdb::io::Stream(os).write(openvdb::GridCPtrVec{make_float_grid(0.0f)});
    }
    CHECK_THROWS_AS(VdbDecoder(streamed.string()), VdbUnsupported);
}

TEST_CASE("vdb decoder: the file window reads ranges across refills and stops at its limit",
          "[vdb_decoder]") {
    const auto dir = scratch("window");
    const auto path = dir / "bytes.bin";
    std::string bytes(10000, '\0');
    for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = char((i * 7 + 3) & 0xff);
    std::ofstream(path, std::ios::binary | std::ios::trunc).write(bytes.data(), std::streamsize(bytes.size()));
    const pyre::detail::ReadableFile file(path.string());
    // A small read-ahead, so that ranges straddle refills and some reach past one.
    pyre::detail::FileWindow window(file.fd(), 9000, 64);
    std::mt19937 rng(5);
    for (int trial = 0; trial < 2000; ++trial) {
        const std::size_t pos = rng() % 8900, n = 1 + rng() % 100;
        INFO("bytes " << pos << " + " << n);
        const unsigned char* p = window.bytes(pos, n);
        CHECK(std::memcmp(p, bytes.data() + pos, n) == 0);
    }
    CHECK(std::memcmp(window.bytes(8990, 10), bytes.data() + 8990, 10) == 0);
    CHECK_THROWS_WITH(window.bytes(8995, 10), Catch::Contains("run past byte 9000"));
    // A limit beyond the file's end: the short read is an error, not stale bytes.
    window.set_limit(20000);
    CHECK(std::memcmp(window.bytes(9990, 10), bytes.data() + 9990, 10) == 0);
    CHECK_THROWS_WITH(window.bytes(9995, 10), Catch::Contains("the file ends before byte 10005"));
}

TEST_CASE("vdb decoder: a file cut short after it was opened gives an error, not SIGBUS",
          "[vdb_decoder]") {
    const auto dir = scratch("shrinking");
    const auto path = dir / "shrinking.vdb";
    openvdb::MetaMap meta;
    add_meta(meta, "file");
    const auto write = [&] {
        write_vdb(path, {make_float_grid(2.0f), make_vec3_grid(openvdb::Vec3s(0.5f, -1.0f, 0.0f))},
                  openvdb::io::COMPRESS_NONE, meta);
    };
    write();
    const auto whole = fs::file_size(path);
    for (const bool trees_read : {false, true}) {
        for (const double keep : {0.99, 0.5}) {
            INFO("cut to " << keep << " of the file, " << (trees_read ? "after" : "before")
                           << " the trees were read");
            const VdbDecoder decoder(path.string());  // header and descriptors read
            if (trees_read)
                for (const auto& g : decoder.grids()) (void)decoder.active_box(g);
            fs::resize_file(path, static_cast<std::uintmax_t>(keep * double(whole)));
            try {
                decode_all_of(decoder);
                FAIL_CHECK("no error");
            } catch (const std::runtime_error& e) {
                CHECK_THAT(e.what(), Catch::Contains("truncated"));
            }
            write();
        }
    }
}
