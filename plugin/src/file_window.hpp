#pragma once
// Byte ranges of an open file read with pread into one reused buffer, for data that is
// read once from front to back (a VDB grid's leaf buffers). On a virtual machine each
// page of a file mapping costs a fault (~2 µs) the first time a process touches it,
// while the kernel copies page-cache pages at several GB/s: a 29 MB VDB file is read in
// 7 ms this way, against 18 ms touched through a mapping.
#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

namespace pyre::detail {

class FileWindow {
  public:
    // Reads from `fd` (which must stay open) no further than byte `limit`; each refill
    // reads `read_ahead_bytes` or more at once.
    FileWindow(int fd, std::size_t limit, std::size_t read_ahead_bytes = std::size_t(256) << 10)
        : fd_(fd), limit_(limit), read_ahead_(read_ahead_bytes) {}

    // Later refills stop at `limit` (the end of the range being read).
    void set_limit(std::size_t limit) { limit_ = limit; }

    // The bytes [pos, pos + n) of the file, valid until the next call. Throws
    // std::runtime_error("truncated ...") when they lie past the limit or the file ends
    // before them.
    const unsigned char* bytes(std::size_t pos, std::size_t n) {
        if (pos >= begin_ && n <= buffer_.size() && pos - begin_ <= buffer_.size() - n)
            return buffer_.data() + (pos - begin_);
        if (pos > limit_ || n > limit_ - pos)
            throw std::runtime_error("truncated: " + std::to_string(n) + " bytes at byte " +
                                     std::to_string(pos) + " run past byte " +
                                     std::to_string(limit_));
        const std::size_t want = std::min(limit_ - pos, std::max(n, read_ahead_));
        buffer_.resize(want);
        std::size_t got = 0;
        while (got < want) {
            const ssize_t r = ::pread(fd_, buffer_.data() + got, want - got,
                                      static_cast<off_t>(pos + got));
            if (r < 0 && errno == EINTR) continue;
            if (r <= 0) break;
            got += static_cast<std::size_t>(r);
        }
        begin_ = pos;
        if (got < n) {
            buffer_.clear();
            throw std::runtime_error("truncated: the file ends before byte " +
                                     std::to_string(pos + n));
        }
        buffer_.resize(got);
        return buffer_.data();
    }

  private:
    int fd_;
    std::size_t limit_;
    std::size_t read_ahead_;
    std::size_t begin_ = 0;  // file offset of buffer_[0]
    std::vector<unsigned char> buffer_;
};

}  // namespace pyre::detail
