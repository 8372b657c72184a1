#pragma once
// Scratch folders for tests. CTest runs every test case as its own process, several
// at once, so each folder's name carries the process id; folders are removed when the
// process ends.
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

namespace pyre::test {

inline std::filesystem::path scratch_dir(const std::string& name) {
    namespace fs = std::filesystem;
    struct Registry {
        std::vector<fs::path> dirs;
        ~Registry() {
            std::error_code ec;
            for (const auto& d : dirs) fs::remove_all(d, ec);
        }
    };
    static Registry registry;
    const fs::path dir =
        fs::temp_directory_path() / ("pyre_test_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    registry.dirs.push_back(dir);
    return dir;
}

}  // namespace pyre::test
