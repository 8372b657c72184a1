#pragma once
// A progress bar with ETA on a terminal; silent when stderr is not a terminal
// (logs, CI) or when --quiet is given. Thread-safe: `advance` may be called from
// worker threads.
#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace pyre::cli {

class Progress {
public:
    Progress(std::string label, long total, bool quiet);
    ~Progress();
    Progress(const Progress&) = delete;
    Progress& operator=(const Progress&) = delete;

    void advance(long n = 1);
    void finish();
    bool enabled() const { return enabled_; }

private:
    void draw(long done, bool final);

    std::string label_;
    long total_;
    bool enabled_;
    bool finished_ = false;
    std::atomic<long> done_{0};
    std::mutex draw_mutex_;
    std::chrono::steady_clock::time_point start_;
    std::chrono::steady_clock::time_point last_draw_;
};

// True unless quiet: whether progress should be drawn on stderr.
bool progress_wanted(bool quiet);

}  // namespace pyre::cli
