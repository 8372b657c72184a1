#include "farm/frame_estimate.hpp"

#include "farm/slurm_chain.hpp"
#include "pyre/core/error.hpp"

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>
#include <sys/wait.h>

namespace pyre::farm {

std::uint64_t parse_memory_estimate(const std::string& text) {
    static const std::regex re("about ([0-9.]+) (B|KiB|MiB|GiB|TiB) of memory at peak \\(estimated\\)");
    std::smatch m;
    if (!std::regex_search(text, m, re)) return 0;
    const std::string unit = m[2].str();
    const int shift = unit == "B" ? 0 : unit == "KiB" ? 10 : unit == "MiB" ? 20 : unit == "GiB" ? 30 : 40;
    return static_cast<std::uint64_t>(std::stod(m[1].str()) * double(std::uint64_t(1) << shift));
}

Measured run_timed(const std::string& pyre, const std::string& args, const std::string& dir) {
    const std::string log = dir + "/estimate.log";
    const std::string command = "cd " + shell_quote(dir) + " && " + shell_quote(pyre) + " " + args + " 2>" + shell_quote(log);
    const auto start = std::chrono::steady_clock::now();
    const int status = std::system(command.c_str());
    Measured m;
    m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::ifstream in(log);
    const std::string output((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::istringstream text(output);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        // The last line that says something (CLI11 ends a bad option's message with
        // "Run with --help for more information.", which says nothing of what failed).
        std::string last, line;
        while (std::getline(text, line))
            if (!line.empty() && line.rfind("Run with --help", 0) != 0) last = line;
        // pyre's own exit codes (2-6) say what failed, a bad input file say: passed on.
        const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 0;
        const ErrorKind kind = code >= 2 && code <= 6 ? ErrorKind(code) : ErrorKind::External;
        throw Error(kind, "timing the first frame: pyre " + args + " failed" +
                                             (last.empty() ? std::string() : ": " + last) +
                                             " (--no-estimate skips the timing; --time and --mem-per-task then set the requests)");
    }
    m.estimated_bytes = parse_memory_estimate(output);
    return m;
}

}  // namespace pyre::farm
