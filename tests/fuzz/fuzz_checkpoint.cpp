// libFuzzer harness: the checkpoint reader of `pyre simulate --resume`
// (standalone/simulate_io/checkpoint.hpp) on any bytes as DIR/.checkpoint/state.pyrecp:
// the header, the checksums and, for a scene of at most 16^3 velocity cells, the solver
// state loaded into a solver of that scene.
#include "fuzz_tally.hpp"
#include "simulate_io/checkpoint.hpp"
#include "pyre/core/error.hpp"
#include "sim/fire_solver.hpp"
#include "scene/scene_file.hpp"

#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

namespace fs = std::filesystem;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static pyre::fuzz::Tally tally("fuzz_checkpoint", {"header and checksums read", "scene parsed", "state loaded"});
    tally.input();
    static const fs::path dir = fs::temp_directory_path() / ("pyre_fuzz_checkpoint_" + std::to_string(::getpid()));
    static const bool made = fs::create_directories(dir / ".checkpoint") || fs::exists(dir);
    if (!made) return 0;
    {
        std::ofstream out(pyre::cli::checkpoint_path(dir.string()), std::ios::binary | std::ios::trunc);
        out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
    }
    try {
        const pyre::cli::CheckpointInfo info = pyre::cli::read_checkpoint_info(dir.string());
        tally.reached(0);
        const pyre::sim::Scene scene = pyre::sim::parse_scene(info.scene_toml, "checkpoint scene");
        tally.reached(1);
        if (long(scene.cells[0]) * scene.cells[1] * scene.cells[2] * scene.scalar_upres * scene.scalar_upres *
                scene.scalar_upres > 16L * 16 * 16 * 8)
            return 0;
        pyre::sim::FireSolver solver(scene);
        pyre::cli::load_checkpoint_state(dir.string(), solver);
        tally.reached(2);
    } catch (const pyre::Error&) {
    }
    return 0;
}
