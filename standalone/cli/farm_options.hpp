#pragma once
// The farm options `pyre bake`, `pyre render` and `pyre validate povray` share
// (cli_support/farm_task.hpp), and the options' part of an output's key.
#include "cli_support/farm_task.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <initializer_list>
#include <string>

namespace pyre::cli {

inline void add_farm_options(CLI::App* cmd, FarmTaskOptions& o) {
    cmd->add_option("--chunk", o.chunk,
                    "Farm: frames per task; this run does task I's frames A+I*N .. A+I*N+N-1 of --frames A-B "
                    "(sequence-wide choices still survey all of A-B)")
        ->check(CLI::Range(1, 1000000));
    cmd->add_option("--task-index", o.task_index,
                    "Farm: the task I (from 0); default with --chunk: $SLURM_ARRAY_TASK_ID - $SLURM_ARRAY_TASK_MIN")
        ->check(CLI::NonNegativeNumber);
    cmd->add_flag("--overwrite", o.overwrite,
                  "Redo frames whose output is complete and records the same options and inputs (default: skip them)");
    cmd->add_flag("--pending", o.pending,
                  "Farm: print the task's frames that would be made (output missing, cut short, or from other "
                  "options or inputs) on one line, and make none");
}

// bake's and render's: the sequence-wide survey made once for every task of a range.
inline void add_survey_options(CLI::App* cmd, FarmTaskOptions& o, const char* what) {
    cmd->add_option("--survey", o.survey,
                    std::string("Farm: keep the sequence-wide survey (") + what +
                        ") in FILE: read when it records this range's inputs and options, else made and written");
    cmd->add_flag("--survey-only", o.survey_only, "Farm: write the --survey FILE and make no frame")
        ->needs("--survey");
}

// Every option of `cmd` but `excluded` (and the farm options, which choose frames, not
// what a frame holds) as `name=value` lines: as given, else the default.
inline std::string options_fingerprint(const CLI::App& cmd, std::initializer_list<const char*> excluded) {
    std::string text;
    for (const CLI::Option* opt : cmd.get_options()) {
        const std::string name = opt->get_name();
        const auto is = [&](const char* n) { return name == n; };
        if (std::any_of(excluded.begin(), excluded.end(), is) || is("--help") || is("--chunk") ||
            is("--task-index") || is("--overwrite") || is("--pending") || is("--survey") || is("--survey-only"))
            continue;
        std::string value;
        if (opt->count() > 0) {
            for (const std::string& r : opt->results()) value += r + ",";
        } else {
            value = "default:" + opt->get_default_str();
        }
        text += name + "=" + value + "\n";
    }
    return text;
}

}  // namespace pyre::cli
