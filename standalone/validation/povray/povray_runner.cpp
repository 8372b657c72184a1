#include "validation/povray/povray_runner.hpp"

#include "pyre/core/error.hpp"

#include <sys/stat.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

namespace fs = std::filesystem;

namespace pyre::povray {

namespace {

bool is_executable(const std::string& path) {
    struct stat st {};
    return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(path.c_str(), X_OK) == 0;
}

// The last `lines` lines of `path` that say something (POV-Ray's error is at the end).
std::string tail_of(const std::string& path, std::size_t lines) {
    std::ifstream in(path);
    std::vector<std::string> all;
    for (std::string line; std::getline(in, line);)
        if (line.find_first_not_of(" \t\r-=") != std::string::npos &&
            line.find("povray.conf") == std::string::npos)
            all.push_back(line);
    std::string out;
    for (std::size_t i = all.size() > lines ? all.size() - lines : 0; i < all.size(); ++i)
        out += "\n  | " + all[i];
    return out;
}

}  // namespace

std::string find_povray() {
    const char* override_path = std::getenv("PYRE_POVRAY");
    if (override_path && *override_path) {
        if (!is_executable(override_path))
            throw Error(ErrorKind::External, std::string("PYRE_POVRAY=") + override_path +
                                                 ": not an executable file");
        return override_path;
    }
    const char* path_env = std::getenv("PATH");
    std::stringstream dirs(path_env ? path_env : "");
    for (std::string dir; std::getline(dirs, dir, ':');) {
        const std::string candidate = (fs::path(dir.empty() ? "." : dir) / "povray").string();
        if (is_executable(candidate)) return candidate;
    }
    throw Error(ErrorKind::External,
                "povray: POV-Ray 3.7 is not installed or not on PATH; install it with "
                "`apt-get install povray` (Debian/Ubuntu) or set PYRE_POVRAY to its path");
}

ProcessRun run_process(const std::string& exe, const std::vector<std::string>& argv,
                       const std::string& directory, const std::string& log_path) {
    std::vector<std::string> args = argv;
    std::vector<char*> cargv;
    for (auto& a : args) cargv.push_back(a.data());
    cargv.push_back(nullptr);

    ProcessRun run;
    const auto start = std::chrono::steady_clock::now();
    const pid_t pid = ::fork();
    if (pid < 0)
        throw Error(ErrorKind::External, exe + ": cannot start a process: " + std::strerror(errno));
    if (pid == 0) {
        // Child: only async-signal-safe calls until exec. The log first: a relative path
        // names it from the parent's directory, not `directory`.
        const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd < 0) ::_exit(125);
        ::dup2(fd, STDOUT_FILENO);
        ::dup2(fd, STDERR_FILENO);
        ::close(fd);
        if (::chdir(directory.c_str()) != 0) ::_exit(126);
        const int devnull = ::open("/dev/null", O_RDONLY);
        if (devnull >= 0) ::dup2(devnull, STDIN_FILENO);
        ::execv(exe.c_str(), cargv.data());
        ::_exit(127);
    }
    while (::waitpid(pid, &run.status, 0) < 0) {
        if (errno != EINTR)
            throw Error(ErrorKind::External, exe + ": waiting for it failed: " + std::strerror(errno));
    }
    run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return run;
}

PovRunResult run_povray(const PovScene& scene) {
    const std::string exe = find_povray();
    PovRunResult result;
    result.log_path = (fs::path(scene.directory) / "povray.log").string();
    std::error_code ec;
    fs::remove(scene.image_path(), ec);  // a stale image must not pass for this run's

    const ProcessRun run = run_process(exe, scene.argv, scene.directory, result.log_path);
    result.wall_s = run.wall_s;
    const int status = run.status;

    const std::string where = " rendering " + (fs::path(scene.directory) / scene.scene_file).string();
    if (WIFSIGNALED(status))
        throw Error(ErrorKind::External, "povray was killed by signal " + std::to_string(WTERMSIG(status)) +
                                             where + tail_of(result.log_path, 12));
    const int code = WEXITSTATUS(status);
    if (code == 125)
        throw Error(ErrorKind::External, "povray: cannot write its log " + result.log_path);
    if (code == 126 || code == 127)
        throw Error(ErrorKind::External, "povray: could not run " + exe + " in " + scene.directory);
    if (code != 0)
        throw Error(ErrorKind::External, "povray failed (exit code " + std::to_string(code) + ")" + where +
                                             "; its last messages (full log: " + result.log_path +
                                             "):" + tail_of(result.log_path, 12));
    if (!fs::exists(scene.image_path(), ec))
        throw Error(ErrorKind::External, "povray wrote no image " + scene.image_path() + where +
                                             tail_of(result.log_path, 12));
    return result;
}

}  // namespace pyre::povray
