#pragma once
// Frame patterns: `fire.####.vdb` (one # per digit) or printf-style `fire.%04d.vdb`,
// expanded over a frame range given as `--frames A-B` (or a single frame `A`).
#include <string>
#include <vector>

namespace pyre::cli {

struct FrameRange {
    int first = 0;
    int last = 0;
};

// True when `path` contains a frame pattern (#### or %0Nd).
bool is_frame_pattern(const std::string& path);

// `path` with its pattern replaced by `frame`, zero padded. Throws
// pyre::Error(InvalidArgument) when `path` holds no pattern.
std::string expand_frame(const std::string& path, int frame);

// Parses "A-B" or "A" (A <= B, both >= 0); throws naming --frames on malformed input.
FrameRange parse_frame_range(const std::string& text);

// Input/output path pairs for a run: a single pair when neither path is a pattern;
// one per frame when both are. Throws when only one is a pattern or when a pattern
// is given without a range.
struct FramePaths {
    int frame;
    std::string input;
    std::string output;
};
std::vector<FramePaths> plan_frames(const std::string& input, const std::string& output,
                                    const std::string& frames_option);

}  // namespace pyre::cli
