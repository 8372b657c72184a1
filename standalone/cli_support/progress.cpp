#include "cli_support/progress.hpp"

#include <cstdio>

#include <unistd.h>

namespace pyre::cli {

bool progress_wanted(bool quiet) { return !quiet && ::isatty(STDERR_FILENO) == 1; }

Progress::Progress(std::string label, long total, bool quiet)
    : label_(std::move(label)),
      total_(total > 0 ? total : 1),
      enabled_(progress_wanted(quiet)),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {
    if (enabled_) draw(0, false);
}

Progress::~Progress() { finish(); }

void Progress::advance(long n) {
    const long done = done_.fetch_add(n) + n;
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    std::unique_lock<std::mutex> lock(draw_mutex_, std::try_to_lock);
    if (!lock.owns_lock() || now - last_draw_ < std::chrono::milliseconds(100)) return;
    last_draw_ = now;
    draw(done, false);
}

void Progress::finish() {
    if (finished_) return;
    finished_ = true;
    if (!enabled_) return;
    std::lock_guard<std::mutex> lock(draw_mutex_);
    draw(done_.load(), true);
}

void Progress::draw(long done, bool final) {
    const double elapsed_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double fraction = static_cast<double>(done) / static_cast<double>(total_);
    constexpr int width = 30;
    const int filled = static_cast<int>(fraction * width + 0.5);
    char bar[width + 1];
    for (int i = 0; i < width; ++i) bar[i] = i < filled ? '#' : '.';
    bar[width] = '\0';
    char eta[32] = "--:--";
    if (done > 0 && !final) {
        const double remaining_s = elapsed_s * (1.0 - fraction) / fraction;
        std::snprintf(eta, sizeof eta, "%02d:%02d", static_cast<int>(remaining_s) / 60,
                      static_cast<int>(remaining_s) % 60);
    }
    std::fprintf(stderr, "\r%s [%s] %ld/%ld  %.1fs  %s %s", label_.c_str(), bar, done, total_,
                 elapsed_s, final ? "done" : "ETA", final ? "" : eta);
    if (final) std::fputc('\n', stderr);
    std::fflush(stderr);
}

}  // namespace pyre::cli
