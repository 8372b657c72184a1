// libFuzzer harness: the checkpoint reader of `pyre simulate --resume`
// (standalone/simulate_io/checkpoint.hpp) on any bytes as DIR/.checkpoint/state.pyrecp:
// the header, the checksums and, for a scene of at most 16^3 velocity cells, the solver
// state loaded into a solver of that scene.
// Checksums turn almost every mutation away at the first check, so each input is tried
// twice: as it is, and "resealed" (its sizes and checksums rewritten to match its bytes),
// which lets mutated scenes and states through to the parser and the solver's loader.
#include "fuzz_tally.hpp"
#include "simulate_io/checkpoint.hpp"
#include "pyre/core/error.hpp"
#include "sim/fire_solver.hpp"
#include "scene/scene_file.hpp"

#include <zlib.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include <unistd.h>

namespace fs = std::filesystem;

namespace {

std::uint32_t crc32_of(const std::string& bytes) {
    return std::uint32_t(::crc32(::crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(bytes.data()),
                                 uInt(bytes.size())));
}

// `bytes` with its state_bytes, state_crc32 and header_crc32 lines rewritten to match
// its header and state (the layout of checkpoint.cpp's format 2); none when it does not
// have that layout.
std::optional<std::string> resealed(const std::string& bytes) {
    const std::size_t sizes = bytes.find("\nstate_bytes=");
    if (sizes == std::string::npos) return std::nullopt;
    const std::size_t marker = bytes.find("\nstate\n", sizes);
    if (marker == std::string::npos) return std::nullopt;
    const std::string state = bytes.substr(marker + 7);
    std::string header = bytes.substr(0, sizes + 1);
    char line[64];
    std::snprintf(line, sizeof line, "state_bytes=%zu\nstate_crc32=%08x\n", state.size(), crc32_of(state));
    header += line;
    std::snprintf(line, sizeof line, "header_crc32=%08x\nstate\n", crc32_of(header));
    return header + line + state;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static pyre::fuzz::Tally tally("fuzz_checkpoint", {"header and checksums read", "scene parsed", "state loaded"});
    static const fs::path dir = fs::temp_directory_path() / ("pyre_fuzz_checkpoint_" + std::to_string(::getpid()));
    static const bool made = fs::create_directories(dir / ".checkpoint") || fs::exists(dir);
    if (!made) return 0;
    const std::string raw(reinterpret_cast<const char*>(data), size);
    const std::optional<std::string> sealed = resealed(raw);
    for (const std::string* bytes : {&raw, sealed && *sealed != raw ? &*sealed : nullptr}) {
        if (!bytes) continue;
        tally.input();
        {
            std::ofstream out(pyre::cli::checkpoint_path(dir.string()), std::ios::binary | std::ios::trunc);
            out.write(bytes->data(), std::streamsize(bytes->size()));
        }
        try {
            const pyre::cli::CheckpointInfo info = pyre::cli::read_checkpoint_info(dir.string());
            tally.reached(0);
            const pyre::sim::Scene scene = pyre::sim::parse_scene(info.scene_toml, "checkpoint scene");
            tally.reached(1);
            if (long(scene.cells[0]) * scene.cells[1] * scene.cells[2] * scene.scalar_upres * scene.scalar_upres *
                    scene.scalar_upres > 16L * 16 * 16 * 8)
                continue;
            pyre::sim::FireSolver solver(scene);
            pyre::cli::load_checkpoint_state(dir.string(), solver);
            tally.reached(2);
        } catch (const pyre::Error&) {
        }
    }
    return 0;
}
