#pragma once
// The subcommands of `pyre`. Each cmd_*.cpp registers one on the app and runs it.
#include <CLI/CLI.hpp>

#include <functional>
#include <string>

namespace pyre::cli {

// Options every subcommand shares (given before or after the subcommand name).
struct GlobalOptions {
    int threads = 0;          // 0: all cores (OpenMP's default)
    bool quiet = false;       // no progress bar, no informational messages
    std::string ocio_config;  // empty: $OCIO, else pyre's built-in config
};

// A registered subcommand's body: returns the process exit code.
using CommandRun = std::function<int()>;

CommandRun add_bake_command(CLI::App& app, const GlobalOptions& global);
CommandRun add_render_command(CLI::App& app, const GlobalOptions& global);
CommandRun add_simulate_command(CLI::App& app, const GlobalOptions& global);
CommandRun add_export_command(CLI::App& app, const GlobalOptions& global);
CommandRun add_validate_command(CLI::App& app, const GlobalOptions& global);

}  // namespace pyre::cli
