#pragma once
// Tests that need a program from outside pyre (povray, ociocheck, a user namespace for
// tmpfs). When it is missing the test case ends with exit status 77, which CTest reports
// as skipped (SKIP_RETURN_CODE, set by pyre_add_test): a user's machine without POV-Ray
// still runs everything else. CI installs every tool, so .ci/run fails on any skip.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>

#include <unistd.h>

namespace pyre::test {

constexpr int kSkipExitCode = 77;

[[noreturn]] inline void skip_test(const std::string& reason) {
    std::fprintf(stderr, "skipped: %s\n", reason.c_str());
    std::fflush(stderr);
    std::_Exit(kSkipExitCode);
}

// True when `program` is an executable file in one of $PATH's folders.
inline bool on_path(const std::string& program) {
    const char* path = std::getenv("PATH");
    std::stringstream folders(path ? path : "");
    for (std::string folder; std::getline(folders, folder, ':');) {
        const std::filesystem::path candidate = std::filesystem::path(folder.empty() ? "." : folder) / program;
        if (::access(candidate.c_str(), X_OK) == 0 && std::filesystem::is_regular_file(candidate)) return true;
    }
    return false;
}

// Skips the test case (exit 77) unless `program` is on $PATH; `package` is the Debian
// package that provides it.
inline void require_tool(const std::string& program, const std::string& package) {
    if (!on_path(program))
        skip_test(program + " is not on PATH (apt-get install " + package + ", or scripts/install-deps.sh)");
}

}  // namespace pyre::test
