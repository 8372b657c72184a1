#pragma once
// The memory a run may use, and the check that refuses work needing more before
// anything is allocated (docs/reliability.md, "Memory").
#include "pyre/core/error.hpp"

#include <cstdint>
#include <string>

namespace pyre {

struct MemoryLimit {
    std::uint64_t bytes = 0;  // 0: no limit known
    std::string source;       // what sets it: "MemAvailable", "the cgroup's memory.max", "--max-memory"

    // The least of the system's available memory (/proc/meminfo's MemAvailable), the
    // memory limit of this process's cgroup and its ancestors (v2 memory.max, v1
    // memory.limit_in_bytes), the room the address-space limit (RLIMIT_AS) leaves beyond
    // what the process already maps, and `requested_bytes` (0: none), named
    // `requested_source`.
    static MemoryLimit of_this_process(std::uint64_t requested_bytes = 0,
                                       const std::string& requested_source = "the requested limit");
};

// Throws Error(kind) "<what> needs about N GiB of memory, more than the M GiB <limit.source>
// allows" when needed_bytes exceeds a known limit.
void require_memory(const std::string& what, std::uint64_t needed_bytes, const MemoryLimit& limit, ErrorKind kind);

// The resident set size of this process now (/proc/self/status VmRSS) and its peak since
// the process began or last exec'd (VmHWM); 0 when unknown.
std::uint64_t resident_bytes_of_this_process();
std::uint64_t peak_resident_bytes_of_this_process();

// "1.5 GiB", "340 MiB", "12 KiB", "800 B".
std::string format_bytes(std::uint64_t bytes);

}  // namespace pyre
