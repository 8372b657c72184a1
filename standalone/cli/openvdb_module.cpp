#include "cli/commands.hpp"

#include "pyre/core/error.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <climits>
#include <string>

namespace pyre::cli {

namespace {

// pyre-openvdb.so in the directory of the running executable.
std::string module_path() {
    char exe[PATH_MAX];
    const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof exe - 1);
    std::string dir = ".";
    if (n > 0) {
        const std::string self(exe, static_cast<std::size_t>(n));
        dir = self.substr(0, self.find_last_of('/'));
    }
    return dir + "/pyre-openvdb.so";
}

const OpenVdbModule& load() {
    const std::string path = module_path();
    // Never unloaded: commands and media it made live until the process exits.
    void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE);
    if (!handle)
        throw Error(ErrorKind::External,
                    "cannot load pyre's OpenVDB module " + path + " (" + ::dlerror() +
                        "); it is built beside the pyre executable");
    using Entry = const OpenVdbModule* (*)();
    const auto entry = reinterpret_cast<Entry>(::dlsym(handle, kOpenVdbModuleEntry));
    const OpenVdbModule* module = entry ? entry() : nullptr;
    if (!module || module->abi_version != kOpenVdbModuleAbi)
        throw Error(ErrorKind::External,
                    path + ": not the OpenVDB module of this pyre build (rebuild pyre)");
    return *module;
}

}  // namespace

const OpenVdbModule& openvdb_module() {
    static const OpenVdbModule& module = load();
    return module;
}

GridMedium read_medium_with_openvdb(const std::string& path, const MediumOptions& options) {
    return openvdb_module().read_medium(path, options);
}

}  // namespace pyre::cli
