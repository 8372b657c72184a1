#include "commands.hpp"
#include "pyre/error.hpp"

namespace pyre::cli {

CommandRun add_export_command(CLI::App& app, const GlobalOptions& /*global*/) {
    app.add_subcommand("export", "(not available in this build)");
    return [] () -> int {
        throw Error(ErrorKind::InvalidArgument, "'pyre export' is not available in this build");
    };
}

}  // namespace pyre::cli
