#pragma once
// Solver checkpoints of `pyre simulate` in OUT/.checkpoint/state.pyrecp: the scene
// (as TOML), the adapting white, the thread count and the frame reached, followed by
// FireSolver::save_state. A run resumed from it continues bitwise identically to an
// uninterrupted one when the thread count is the same.
#include "sim/fire_solver.hpp"

#include <string>

namespace pyre::cli {

struct CheckpointInfo {
    std::string scene_toml;        // sim::scene_to_toml of the scene simulated
    double adapting_white_K = 0;   // the sequence's adapting white, baked into every frame
    int frames_done = 0;
    int threads = 0;               // OpenMP threads of the run that wrote it
};

// OUT/.checkpoint
std::string checkpoint_dir(const std::string& out_dir);
// OUT/.checkpoint/state.pyrecp
std::string checkpoint_path(const std::string& out_dir);

// Writes `info` and the solver's state atomically (temporary file + rename).
// Throws pyre::Error(OutputFile) naming the path on failure.
void write_checkpoint(const std::string& out_dir, const CheckpointInfo& info, const sim::FireSolver& solver);

// True when OUT holds a checkpoint.
bool has_checkpoint(const std::string& out_dir);

// Reads the header of OUT's checkpoint. Throws pyre::Error(InputFile) naming the
// file when it is unreadable or not a pyre checkpoint.
CheckpointInfo read_checkpoint_info(const std::string& out_dir);

// Loads the solver state that follows the header into `solver` (constructed from
// the same scene).
void load_checkpoint_state(const std::string& out_dir, sim::FireSolver& solver);

}  // namespace pyre::cli
