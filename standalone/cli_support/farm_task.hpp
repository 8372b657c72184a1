#pragma once
// What makes `pyre bake`, `pyre render` and `pyre validate povray` safe on a render farm
// (README "On a farm"): one task of a job array takes a chunk of the frame range
// (`--chunk N --task-index I`, the index from Slurm by default), skips a frame whose
// complete output records the same key (a hash of the options and inputs it was made
// from), and reports every frame that failed instead of stopping at the first.
#include "cli_support/frames.hpp"
#include "pyre/core/error.hpp"

#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace pyre::cli {

// The metadata entry (VDB file metadata, EXR attribute, PNG text chunk, validation
// report line) holding an output's key.
inline constexpr const char* kOutputKeyName = "pyre:output_key";

struct FarmTaskOptions {
    int chunk = 0;                  // frames per task; 0: the whole range is this task's
    std::optional<int> task_index;  // none: from Slurm (only with chunk)
    bool overwrite = false;         // redo frames whose output is complete and current
    bool pending = false;           // only print the frames that would be made
    std::string survey;             // the sequence-wide survey's file (empty: none)
    bool survey_only = false;       // make the survey file and no frame
};

// A sequence-wide choice (bake's auto adapting white, render's metered exposure) kept
// in a small text file so that the tasks of a farm run survey the range once: `key =
// HEX` (what it was made from: options and every input of the range) then `name =
// value` lines, numbers to 17 digits, so every task reads the bits the survey found.
using SurveyValues = std::vector<std::pair<std::string, std::string>>;
// The values in `path` when it records `key`; none when it is missing, unreadable or
// made from anything else (then the run surveys and writes it again).
std::optional<SurveyValues> read_survey(const std::string& path, const std::string& key);
// Writes `path` atomically (a temporary beside it, renamed). Throws pyre::Error
// (OutputFile) naming it.
void write_survey(const std::string& path, const std::string& key, const SurveyValues& values);
// "x" to 17 significant digits (a double's round trip).
std::string exact_number(double x);
// The value `name` of `values`, parsed as a number; none when absent or not a number.
std::optional<double> survey_number(const SurveyValues& values, const std::string& name);

// --task-index, else, with --chunk, SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN. Throws
// pyre::Error(InvalidArgument) naming the option or variable when neither gives one.
int resolve_task_index(const FarmTaskOptions& options);

// A run's frames: the whole range (what sequence-wide choices survey: one adapting
// white, one exposure, one camera) and the task's share of it.
struct FarmPlan {
    std::vector<FramePaths> sequence;  // every frame of --frames
    std::vector<FramePaths> task;      // this task's frames (all of them without --chunk)
    bool pattern = false;              // the frames come from a frame pattern (else one file)
};
// plan_frames, then the task's chunk. Throws naming --chunk when it is given without a
// frame pattern and --frames.
FarmPlan plan_farm_frames(const std::string& input, const std::string& output, const std::string& frames_option,
                          const FarmTaskOptions& options);

// The content hash of input files, each read once per run (16 hex digits; an OpenVDB
// file's header UUID, new at every write, left out). A path that
// is not a regular file, or cannot be read, hashes as `unreadable: REASON` (never opened
// when it is not a regular file: a FIFO would block); the command's reader then reports
// it in its own words.
class InputHashes {
  public:
    const std::string& of(const std::string& path);

  private:
    std::mutex mutex_;
    std::map<std::string, std::string> hashes_;
};

// 64-bit content hash of `bytes`, as 16 hex digits (the output key's and InputHashes').
std::string hash_hex(std::string_view bytes);

// An output's key: the hash of named fields (the command, pyre's version, the options,
// the inputs' content hashes), in the order added.
class OutputKey {
  public:
    OutputKey& add(std::string_view name, std::string_view value);
    std::string hex() const { return hash_hex(text_); }

  private:
    std::string text_;
};

// The key an existing output records; none when it has none. Throws pyre::Error when
// the file cannot be read whole (then it is redone).
using RecordedKey = std::function<std::optional<std::string>(const std::string& output)>;

// Which of plan.task's frames must be made: those whose output is missing, unreadable,
// or records a key other than keys[i]; all with --overwrite, and a single file (not a
// frame pattern) always. Unless `quiet`, names the frames skipped on stderr under
// `command`.
std::vector<bool> frames_to_do(const FarmPlan& plan, const std::vector<std::string>& keys,
                               const FarmTaskOptions& options, const RecordedKey& recorded, const char* command,
                               bool quiet);

// The frames of a task still to make, each with its key: frames_to_do's selection.
struct FramesToMake {
    std::vector<FramePaths> frames;
    std::vector<std::string> keys;
};
FramesToMake frames_to_make(const FarmPlan& plan, const std::vector<std::string>& keys,
                            const FarmTaskOptions& options, const RecordedKey& recorded, const char* command,
                            bool quiet);

// --pending: prints the frames of the task that would be made (those frames_to_do
// selects: output missing, cut short, or keyed by other options or inputs) on one line of
// stdout, space-separated (empty when none), and returns the exit code 0. Throws
// pyre::Error(InvalidArgument) for a single file, which has no frames to choose.
int print_pending(const FarmPlan& plan, const std::vector<int>& frames);
int print_pending(const FarmPlan& plan, const FramesToMake& make);

// The frames that failed in a run that goes on past a failure (thread-safe).
class FrameFailures {
  public:
    // `sequence`: the frames come from a frame pattern (the summary names them).
    FrameFailures(const char* command, bool sequence) : command_(command), sequence_(sequence) {}
    FrameFailures(const char* command, const FarmPlan& plan) : FrameFailures(command, plan.pattern) {}
    // Runs `body` for `frame`: a failure of the frame (a file, a numerical failure) is
    // printed at once as `pyre: error: MESSAGE` and remembered; an invalid option or
    // parameter (every frame's, and for the caller to name) is rethrown.
    template <typename Body>
    void attempt(int frame, Body&& body) {
        try {
            body();
        } catch (const Error& e) {
            if (e.kind() == ErrorKind::InvalidArgument) throw;
            add(frame, e);
        }
    }
    // 0 when no frame failed; else, for a sequence, prints `pyre COMMAND: N of M frame(s)
    // failed: LIST`, and returns the first failure's exit code.
    int exit_code(std::size_t frames_run) const;

  private:
    void add(int frame, const Error& error);

    const char* command_;
    bool sequence_;
    mutable std::mutex mutex_;
    std::vector<int> frames_;
    std::optional<ErrorKind> first_;
};

// "3, 5-7, 9": frame numbers, sorted, runs joined.
std::string describe_frames(std::vector<int> frames);

}  // namespace pyre::cli
