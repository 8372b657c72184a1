// `pyre bake` on damaged files: every grid is decoded by pyre before OpenVDB's reader
// sees it, so a corrupt block size (the blosc and zip headers OpenVDB trusts) is exit 3
// naming the file, never a crash. The mutants: every size field of every blosc chunk
// header set to a large value, and seeded random bit flips over the whole file. Inputs
// that are FIFOs, devices or directories (VDBs, scenes, OCIO configs) are refused at once.
#include "support/scratch_dir.hpp"
#include "pyre/openvdb/grid_io.hpp"

#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <sys/wait.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

void spit(const fs::path& p, const std::string& bytes) {
    std::ofstream(p, std::ios::binary) << bytes;
}

struct Outcome {
    bool signalled;
    int code;
    std::string err;
};

Outcome bake(const fs::path& dir, const std::string& input) {
    const fs::path err = dir / "err.txt";
    const std::string cmd = "cd '" + dir.string() + "' && env -u OCIO OMP_NUM_THREADS=1 '" + PYRE_BINARY +
                            "' -q bake '" + input + "' -o out.vdb 2>'" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    fs::remove(dir / "out.vdb");
    // std::system's shell reports a child killed by signal N as exit 128 + N.
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return {!WIFEXITED(status) || code > 128, code, slurp(err)};
}

// A small fire-like volume: values that vary, so that blosc really compresses leaves.
void write_volume(const fs::path& path) {
    pyre::initialize_vdb();
    auto T = openvdb::FloatGrid::create(300.0f);
    T->setName("temperature");
    auto d = openvdb::FloatGrid::create(0.0f);
    d->setName("density");
    auto ta = T->getAccessor();
    auto da = d->getAccessor();
    for (int z = 0; z < 24; ++z)
        for (int y = 0; y < 24; ++y)
            for (int x = 0; x < 24; ++x) {
                const openvdb::Coord c(x, y, z);
                ta.setValue(c, 900.0f + 40.0f * float((x * 7 + y * 3 + z) % 29));
                da.setValue(c, 0.1f * float((x + 2 * y + 3 * z) % 7));
            }
    for (auto& g : {T, d}) g->setTransform(openvdb::math::Transform::createLinearTransform(0.02));
    pyre::write_vdb_atomic(path.string(), {T, d}, openvdb::MetaMap());
}

// Positions of blosc chunk headers: version 2, format version 1, type size 4 (floats).
std::vector<std::size_t> blosc_headers(const std::string& bytes) {
    std::vector<std::size_t> at;
    for (std::size_t i = 8; i + 16 <= bytes.size(); ++i)
        if (bytes[i] == 2 && bytes[i + 1] == 1 && bytes[i + 3] == 4) {
            std::uint32_t nbytes, blocksize, cbytes;
            std::memcpy(&nbytes, &bytes[i + 4], 4);
            std::memcpy(&blocksize, &bytes[i + 8], 4);
            std::memcpy(&cbytes, &bytes[i + 12], 4);
            // A leaf's block: at most 512 floats, the chunk stored just before (int64 size).
            std::int64_t stored;
            std::memcpy(&stored, &bytes[i - 8], 8);
            if (nbytes > 0 && nbytes <= 2048 && cbytes >= 16 && std::int64_t(cbytes) == stored) at.push_back(i);
        }
    return at;
}

}  // namespace

TEST_CASE("pyre bake: corrupt blosc headers and bit flips are exit 3, never a crash", "[bake][cli][reliability]") {
    const fs::path dir = pyre::test::scratch_dir("bake_mutants");
    write_volume(dir / "good.vdb");
    const std::string good = slurp(dir / "good.vdb");
    REQUIRE(bake(dir, "good.vdb").code == 0);

    const std::vector<std::size_t> headers = blosc_headers(good);
    REQUIRE(headers.size() >= 8);  // the volume's leaves are blosc-compressed

    int mutants = 0, refused = 0;
    const auto check = [&](const std::string& bytes, const std::string& what) {
        spit(dir / "mutant.vdb", bytes);
        const Outcome o = bake(dir, "mutant.vdb");
        INFO(what << ": exit " << o.code << ", " << o.err);
        CHECK_FALSE(o.signalled);
        CHECK((o.code == 0 || o.code == 3));
        if (o.code == 3) {
            CHECK_THAT(o.err, Catch::Contains("mutant.vdb"));
            ++refused;
        }
        ++mutants;
    };
    // The uncompressed size (nbytes, the field OpenVDB sizes its copy by), the block
    // size and the compressed size of the first, a middle and the last chunk: large.
    for (std::size_t h : {headers.front(), headers[headers.size() / 2], headers.back()})
        for (std::size_t field : {4u, 8u, 12u}) {
            std::string m = good;
            const std::uint32_t huge = 0x00ffff00u;
            std::memcpy(&m[h + field], &huge, 4);
            check(m, "blosc header at byte " + std::to_string(h) + ", field " + std::to_string(field));
        }
    // Every one of those is a corrupt block that pyre's decoder sees.
    CHECK(refused == mutants);

    std::mt19937 random(20261217);
    std::uniform_int_distribution<std::size_t> byte(64, good.size() - 1);
    for (int k = 0; k < 40; ++k) {
        std::string m = good;
        const std::size_t at = byte(random);
        m[at] = char(m[at] ^ (1 << (k % 8)));
        check(m, "bit " + std::to_string(k % 8) + " of byte " + std::to_string(at));
    }
    INFO(refused << " of " << mutants << " mutants refused");
    CHECK(refused > mutants / 4);
}

TEST_CASE("pyre bake and render refuse a FIFO at once (exit 3), never block on it", "[bake][cli][reliability]") {
    const fs::path dir = pyre::test::scratch_dir("bake_fifo");
    REQUIRE(::mkfifo((dir / "pipe.vdb").c_str(), 0600) == 0);
    for (const std::string args : {"bake pipe.vdb -o out.vdb", "render pipe.vdb -o out.png"}) {
        const fs::path err = dir / "err.txt";
        // timeout: a reader that blocks on the FIFO is killed after 20 s (exit 124).
        const std::string cmd = "cd '" + dir.string() + "' && env -u OCIO timeout 20 '" + PYRE_BINARY + "' -q " +
                                args + " 2>'" + err.string() + "'";
        const int status = std::system(cmd.c_str());
        INFO(args << ": " << slurp(err));
        REQUIRE(WIFEXITED(status));
        CHECK(WEXITSTATUS(status) == 3);
        CHECK_THAT(slurp(err), Catch::Contains("pipe.vdb: not a regular file"));
        CHECK(!fs::exists(dir / "out.vdb"));
        CHECK(!fs::exists(dir / "out.png"));
    }
}

TEST_CASE("a scene or OCIO config that is a FIFO, a device or a directory is refused at once",
          "[simulate][cli][reliability]") {
    const fs::path dir = pyre::test::scratch_dir("special_inputs");
    REQUIRE(::mkfifo((dir / "pipe.toml").c_str(), 0600) == 0);
    fs::create_directories(dir / "folder.toml");
    struct Case {
        std::string args;
        int code;
        std::string message;
    };
    // The FIFOs and /dev/zero used to block for ever; the directory and /dev/null read as
    // an empty scene, so the default scene ran with exit 0.
    const std::vector<Case> cases = {
        {"simulate pipe.toml -o out --frames 1", 3, "pipe.toml: not a regular file"},
        {"simulate /dev/zero -o out --frames 1", 3, "/dev/zero: not a regular file"},
        {"simulate /dev/null -o out --frames 1", 3, "/dev/null: not a regular file"},
        {"simulate folder.toml -o out --frames 1", 3, "folder.toml: not a regular file"},
        {"--ocio pipe.toml simulate -o out --frames 1", 6, "OCIO config 'pipe.toml' cannot be used: not a regular file"},
    };
    for (const Case& c : cases) {
        const fs::path err = dir / "err.txt";
        const std::string cmd = "cd '" + dir.string() + "' && env -u OCIO timeout 20 '" + PYRE_BINARY + "' -q " +
                                c.args + " 2>'" + err.string() + "'";
        const int status = std::system(cmd.c_str());
        INFO(c.args << ": " << slurp(err));
        REQUIRE(WIFEXITED(status));
        CHECK(WEXITSTATUS(status) == c.code);
        CHECK_THAT(slurp(err), Catch::Contains(c.message));
        CHECK(!fs::exists(dir / "out"));
    }
}
