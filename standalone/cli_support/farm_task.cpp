#include "cli_support/farm_task.hpp"

#include "pyre/core/output_file.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>

namespace pyre::cli {

namespace {

// A variable of Slurm's as a task number; none when unset.
std::optional<long> slurm_number(const char* name) {
    const char* text = std::getenv(name);
    if (!text || !*text) return std::nullopt;
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(text, &end, 10);
    if (errno != 0 || *end != '\0' || v < 0)
        throw Error(ErrorKind::InvalidArgument,
                    std::string("$") + name + " '" + text + "': not a task number (give --task-index)");
    return v;
}

// 64 bits of state, mixed a word at a time (multiply-rotate), finished with
// SplitMix64's avalanche: a change anywhere in the input changes the hash.
struct Hash64 {
    std::uint64_t h = 0x9E3779B97F4A7C15ull;
    std::uint64_t length = 0;
    void word(std::uint64_t w) {
        h ^= w * 0xBF58476D1CE4E5B9ull;
        h = (h << 27 | h >> 37) * 0x94D049BB133111EBull;
    }
    void bytes(const unsigned char* p, std::size_t n) {
        length += n;
        std::size_t i = 0;
        for (; i + 8 <= n; i += 8) {
            std::uint64_t w;
            std::memcpy(&w, p + i, 8);
            word(w);
        }
        std::uint64_t tail = 0;
        for (std::size_t k = 0; i + k < n; ++k) tail |= std::uint64_t(p[i + k]) << (8 * k);
        if (i < n) word(tail ^ 0xFF);
    }
    std::string hex() const {
        std::uint64_t z = h ^ length;
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        z ^= z >> 31;
        char text[17];
        std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(z));
        return text;
    }
};

// An OpenVDB file's header holds a random UUID, new each time a file is written
// (io::Archive::writeHeader: magic 8 bytes, file version 4, library version 4 + 4, the
// grid-offsets flag 1, then the UUID as 36 ASCII characters): the same grids written
// twice differ there and nowhere else, so it is left out of a content hash. Blanks it in
// `head` (the file's first bytes) when they are such a header.
void blank_vdb_uuid(unsigned char* head, std::size_t n) {
    constexpr std::size_t at = 21, length = 36;
    static const unsigned char magic[8] = {0x20, 0x42, 0x44, 0x56, 0, 0, 0, 0};
    if (n < at + length || std::memcmp(head, magic, 8) != 0) return;
    for (std::size_t i = 0; i < length; ++i) {
        const unsigned char c = head[at + i];
        const bool dash = i == 8 || i == 13 || i == 18 || i == 23;
        if (dash ? c != '-' : !std::isxdigit(c)) return;
    }
    std::memset(head + at, '0', length);
}

std::string hash_file(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) return "unreadable: not a regular file";
    struct Close {
        void operator()(std::FILE* f) const { std::fclose(f); }
    };
    std::unique_ptr<std::FILE, Close> file(std::fopen(path.c_str(), "rb"));
    if (!file) return std::string("unreadable: ") + std::strerror(errno);
    Hash64 h;
    // 64 KiB: below malloc's mmap threshold, which a larger block freed would raise for the
    // rest of the process (render sizes its heap before it marches).
    std::vector<unsigned char> block(std::size_t(64) << 10);
    std::size_t n;
    // Whole blocks of 8-byte words: the same hash as hash_hex of the whole file.
    for (bool first = true; (n = std::fread(block.data(), 1, block.size(), file.get())) > 0; first = false) {
        if (first) blank_vdb_uuid(block.data(), n);
        h.bytes(block.data(), n);
    }
    if (std::ferror(file.get())) return std::string("unreadable: ") + std::strerror(errno);
    return h.hex();
}

}  // namespace

int resolve_task_index(const FarmTaskOptions& options) {
    if (options.task_index) return *options.task_index;
    const std::optional<long> id = slurm_number("SLURM_ARRAY_TASK_ID");
    if (!id)
        throw Error(ErrorKind::InvalidArgument,
                    "--chunk without --task-index: give --task-index I, or run as a Slurm array task "
                    "($SLURM_ARRAY_TASK_ID is not set)");
    const long first = slurm_number("SLURM_ARRAY_TASK_MIN").value_or(0);
    if (*id < first)
        throw Error(ErrorKind::InvalidArgument, "$SLURM_ARRAY_TASK_ID is below $SLURM_ARRAY_TASK_MIN");
    return static_cast<int>(*id - first);
}

FarmPlan plan_farm_frames(const std::string& input, const std::string& output, const std::string& frames_option,
                          const FarmTaskOptions& options) {
    FarmPlan plan;
    plan.sequence = plan_frames(input, output, frames_option);
    plan.pattern = is_frame_pattern(input);
    if (options.chunk == 0 && !options.task_index) {
        plan.task = plan.sequence;
        return plan;
    }
    if (options.chunk == 0) throw Error(ErrorKind::InvalidArgument, "--task-index needs --chunk N (frames per task)");
    if (frames_option.empty())
        throw Error(ErrorKind::InvalidArgument, "--chunk needs a frame pattern and --frames A-B to divide");
    const FrameRange range = parse_frame_range(frames_option);
    const FrameRange mine = task_frames(range, options.chunk, resolve_task_index(options));
    for (const FramePaths& f : plan.sequence)
        if (f.frame >= mine.first && f.frame <= mine.last) plan.task.push_back(f);
    return plan;
}

std::string hash_hex(std::string_view bytes) {
    Hash64 h;
    h.bytes(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
    return h.hex();
}

const std::string& InputHashes::of(const std::string& path) {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        if (auto it = hashes_.find(path); it != hashes_.end()) return it->second;
    }
    const std::string hash = hash_file(path);
    std::lock_guard<std::mutex> lock(mutex_);
    return hashes_.emplace(path, hash).first->second;
}

OutputKey& OutputKey::add(std::string_view name, std::string_view value) {
    // Lengths first: no two lists of fields give the same text.
    text_ += std::to_string(name.size()) + ":" + std::string(name) + "=" + std::to_string(value.size()) + ":" +
             std::string(value) + "\n";
    return *this;
}

std::vector<bool> frames_to_do(const FarmPlan& plan, const std::vector<std::string>& keys,
                               const FarmTaskOptions& options, const RecordedKey& recorded, const char* command,
                               bool quiet) {
    const std::vector<FramePaths>& task = plan.task;
    std::vector<bool> todo(task.size(), true);
    if (options.overwrite || !plan.pattern) return todo;
    std::vector<int> skipped;
    for (std::size_t i = 0; i < task.size(); ++i) {
        std::optional<std::string> key;
        try {
            key = recorded(task[i].output);
        } catch (const Error&) {
            key.reset();  // missing, cut short, not readable: made again
        }
        if (key && *key == keys[i]) {
            todo[i] = false;
            skipped.push_back(task[i].frame);
        }
    }
    if (!quiet && !skipped.empty())
        std::fprintf(stderr, "pyre %s: frame(s) %s already done (complete, same options and inputs): skipped "
                             "(--overwrite redoes them)\n",
                     command, describe_frames(skipped).c_str());
    return todo;
}

FramesToMake frames_to_make(const FarmPlan& plan, const std::vector<std::string>& keys,
                            const FarmTaskOptions& options, const RecordedKey& recorded, const char* command,
                            bool quiet) {
    const std::vector<bool> todo = frames_to_do(plan, keys, options, recorded, command, quiet);
    FramesToMake make;
    for (std::size_t i = 0; i < todo.size(); ++i)
        if (todo[i]) {
            make.frames.push_back(plan.task[i]);
            make.keys.push_back(keys[i]);
        }
    return make;
}

std::optional<SurveyValues> read_survey(const std::string& path, const std::string& key) {
    std::ifstream in(path);
    if (!in) return std::nullopt;
    SurveyValues values;
    bool keyed = false;
    for (std::string line; std::getline(in, line);) {
        const auto eq = line.find(" = ");
        if (eq == std::string::npos) continue;
        const std::string name = line.substr(0, eq), value = line.substr(eq + 3);
        if (name == "key") keyed = value == key;
        else values.emplace_back(name, value);
    }
    if (!keyed) return std::nullopt;
    return values;
}

void write_survey(const std::string& path, const std::string& key, const SurveyValues& values) {
    std::string text = "key = " + key + "\n";
    for (const auto& [name, value] : values) text += name + " = " + value + "\n";
    write_file_atomic(path, text);
}

std::string exact_number(double x) {
    char text[40];
    std::snprintf(text, sizeof text, "%.17g", x);
    return text;
}

std::optional<double> survey_number(const SurveyValues& values, const std::string& name) {
    for (const auto& [n, v] : values)
        if (n == name) {
            char* end = nullptr;
            const double x = std::strtod(v.c_str(), &end);
            if (end != v.c_str() && *end == '\0') return x;
            return std::nullopt;
        }
    return std::nullopt;
}

int print_pending(const FarmPlan& plan, const std::vector<int>& frames) {
    if (!plan.pattern)
        throw Error(ErrorKind::InvalidArgument, "--pending needs a frame pattern (fire.####.vdb) and --frames A-B");
    std::string line;
    for (int f : frames) line += (line.empty() ? "" : " ") + std::to_string(f);
    std::printf("%s\n", line.c_str());
    return 0;
}

int print_pending(const FarmPlan& plan, const FramesToMake& make) {
    std::vector<int> frames;
    for (const FramePaths& f : make.frames) frames.push_back(f.frame);
    return print_pending(plan, frames);
}

void FrameFailures::add(int frame, const Error& error) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::fprintf(stderr, "pyre: error: %s\n", error.what());
    frames_.push_back(frame);
    if (!first_) first_ = error.kind();
}

int FrameFailures::exit_code(std::size_t frames_run) const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!first_) return 0;
    if (sequence_)
        std::fprintf(stderr, "pyre %s: %zu of %zu frame(s) failed: %s\n", command_, frames_.size(), frames_run,
                 describe_frames(frames_).c_str());
    return static_cast<int>(*first_);
}

std::string describe_frames(std::vector<int> frames) {
    std::sort(frames.begin(), frames.end());
    frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
    std::string text;
    for (std::size_t i = 0; i < frames.size();) {
        std::size_t j = i;
        while (j + 1 < frames.size() && frames[j + 1] == frames[j] + 1) ++j;
        if (!text.empty()) text += ", ";
        text += std::to_string(frames[i]);
        if (j > i) text += "-" + std::to_string(frames[j]);
        i = j + 1;
    }
    return text;
}

}  // namespace pyre::cli
