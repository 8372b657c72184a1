#pragma once
// `pyre farm slurm`'s job chain: the scripts a wrangler reads, edits and submits. The
// simulation is one job (sequential in time; requeued, it resumes from its checkpoint);
// bake, render and the optional POV-Ray validation are job arrays of `--chunk` frames a
// task, render and validate after the whole bake (each of their tasks reads the range's
// first frame); the range-wide surveys (bake's auto white, a PNG sequence's exposure) run
// once as their own jobs and the tasks read their files. Nothing here runs Slurm.
#include "cli_support/frames.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace pyre::farm {

// A stage's request: memory and wall time per task, and how they were found.
struct StageRequest {
    std::uint64_t memory_bytes = 0;
    int minutes = 0;
    std::string basis;  // a comment line: "frame 1 baked in 0.4 s, about 76 MiB (pyre's estimate)"
};

struct ChainSpec {
    std::string pyre;      // absolute path of the pyre executable the tasks run
    std::string dir;       // absolute job directory: scripts, logs/, sim/, bake/, render/, validate/
    std::string scene;     // scene file to simulate; empty: the embedded default scene
    std::string sequence;  // VDB frames to bake instead of simulating (a frame pattern); empty: simulate
    cli::FrameRange frames;
    int chunk = 1;     // frames per array task
    int throttle = 0;  // array tasks running at once (%N); 0: no limit
    int threads = 1;   // --cpus-per-task and pyre --threads
    std::string partition, account;
    std::vector<std::string> sbatch_lines;  // extra `#SBATCH` lines, verbatim (without "#SBATCH ")
    std::string bake_args, render_args, validate_args;  // shell words added to each command
    std::string image_extension = "png";
    bool validate = false;   // a `pyre validate povray` array after the bake
    StageRequest simulate, bake, render, validation;
};

struct ChainFile {
    std::string name;  // in ChainSpec::dir
    std::string text;
    bool executable = false;
};

// farm.env, simulate.sbatch (unless a sequence is given), bake-survey.sbatch (one job:
// --adapt auto's white over the range, before the bake array), bake.sbatch,
// render-survey.sbatch (PNG only: the metered exposure over the range, after the bake),
// render.sbatch, validate.sbatch (with validate), submit.sh and resubmit.sh.
std::vector<ChainFile> slurm_chain(const ChainSpec& spec);

// How many array tasks the chain's arrays have.
int chain_tasks(const ChainSpec& spec);

// `text` quoted for the shell (single quotes).
std::string shell_quote(const std::string& text);

// A frame pattern (fire.####.vdb or fire.%04d.vdb) in printf form (fire.%04d.vdb), for
// the scripts' checks of which frames exist.
std::string printf_pattern(const std::string& pattern);

}  // namespace pyre::farm
