#pragma once
// The bytes of one libFuzzer input as a file that pyre's readers open by name: an
// anonymous memory file (memfd), named /proc/self/fd/N, closed with the object.
#include <cstddef>
#include <cstdint>
#include <string>

#include <sys/mman.h>
#include <unistd.h>

namespace pyre::fuzz {

class InputFile {
  public:
    InputFile(const std::uint8_t* data, std::size_t size) : fd_(::memfd_create("pyre-fuzz", MFD_CLOEXEC)) {
        for (std::size_t done = 0; fd_ >= 0 && done < size;) {
            const ssize_t n = ::write(fd_, data + done, size - done);
            if (n <= 0) break;
            done += std::size_t(n);
        }
    }
    ~InputFile() {
        if (fd_ >= 0) ::close(fd_);
    }
    InputFile(const InputFile&) = delete;
    InputFile& operator=(const InputFile&) = delete;
    bool ok() const { return fd_ >= 0; }
    std::string path() const { return "/proc/self/fd/" + std::to_string(fd_); }

  private:
    int fd_;
};

}  // namespace pyre::fuzz
