#pragma once
// Byte ranges of an open file read with pread into one reused buffer (vdb_decoder.cpp).
// Unlike a mapping, a file that shrinks while it is read gives an error, not SIGBUS; and
// each page of a mapping costs a fault the first time a process touches it (dear on
// virtual machines), while read() copies page-cache pages in bulk: reading a whole VDB
// this way is faster than touching it through a mapping.
#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace pyre::detail {

// A file open for reading, and its size when opened.
class ReadableFile {
  public:
    // Throws std::runtime_error with the reason (the caller names the file).
    explicit ReadableFile(const std::string& path) {
        fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
        if (fd_ < 0) throw std::runtime_error("cannot be opened for reading");
        struct stat st {};
        if (::fstat(fd_, &st) != 0 || st.st_size <= 0) {
            ::close(fd_);
            throw std::runtime_error("cannot read its size");
        }
        size_ = static_cast<std::size_t>(st.st_size);
    }
    ~ReadableFile() { ::close(fd_); }
    ReadableFile(const ReadableFile&) = delete;
    ReadableFile& operator=(const ReadableFile&) = delete;
    int fd() const { return fd_; }
    std::size_t size() const { return size_; }

  private:
    int fd_ = -1;
    std::size_t size_ = 0;
};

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
