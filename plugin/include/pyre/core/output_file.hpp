#pragma once
// pyre's one atomic writer: every output (VDB, EXR, PNG, df3, POV-Ray scene,
// checkpoint, log) appears whole under its name or not at all (docs/reliability.md,
// "Writes").
//
// The bytes go to a temporary in the destination's directory, named
// `.NAME.pyre-tmp.HOST.PID.N`; every write is checked (the first failure is kept and
// reported at commit, whatever the encoder above did with it); commit() flushes,
// fsyncs and closes the temporary, checking each, renames it over NAME and fsyncs the
// directory. Any failure removes the temporary and throws pyre::Error(OutputFile)
// naming NAME and the system's reason; an existing file of that name is untouched. A
// writer destroyed without commit() removes its temporary.
//
// Temporaries left by killed runs are removed when a writer first opens a directory:
// this host's whose process is gone, and any host's older than 24 hours (farm tasks on
// several hosts share directories).
#include <cstddef>
#include <memory>
#include <ostream>
#include <string>
#include <string_view>

namespace pyre {

class AtomicFile {
  public:
    // Creates the temporary beside `path`. Throws Error(OutputFile) naming `path` when
    // its directory does not exist or the temporary cannot be created. `executable`:
    // the file gets execute permission (scripts).
    explicit AtomicFile(std::string path, bool executable = false);
    ~AtomicFile();
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    const std::string& path() const { return path_; }
    // A seekable binary stream into the temporary. Encoders may ignore its state: a
    // failed write is remembered and reported by commit().
    std::ostream& stream();
    // Publishes the file under path() (see above). Call once.
    void commit();

  private:
    class Buffer;
    std::string path_;
    std::string temporary_;
    std::unique_ptr<Buffer> buffer_;
    std::unique_ptr<std::ostream> stream_;
    bool committed_ = false;
};

// The whole of `bytes` as `path`, through an AtomicFile.
void write_file_atomic(const std::string& path, std::string_view bytes, bool executable = false);

// Throws pyre::Error(OutputFile) when `path`'s directory does not exist or its file name
// is longer than NAME_MAX (a check before long work; AtomicFile checks again).
void require_output_directory(const std::string& path);

namespace detail {
// Whether `name` (a file name, no directory) is an AtomicFile temporary, and if so its
// host and process id.
bool parse_temporary_name(const std::string& name, std::string* host, long* pid);
// Removes the stale temporaries of `directory` (see above); returns how many.
std::size_t remove_stale_temporaries(const std::string& directory);
}  // namespace detail

}  // namespace pyre
