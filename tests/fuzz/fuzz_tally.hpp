#pragma once
// How far a harness's inputs get: counts of the inputs that reached each stage (parsed,
// verified, decoded ...), printed when the fuzzer exits. A harness whose inputs all stop
// at the first check proves nothing about what lies behind it.
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

namespace pyre::fuzz {

class Tally {
  public:
    Tally(std::string harness, std::vector<std::string> stages)
        : harness_(std::move(harness)), stages_(std::move(stages)), reached_(stages_.size(), 0) {}
    ~Tally() {
        std::fprintf(stderr, "%s: %llu inputs", harness_.c_str(), inputs_);
        for (std::size_t s = 0; s < stages_.size(); ++s)
            std::fprintf(stderr, "; %s %llu (%.1f %%)", stages_[s].c_str(), reached_[s],
                         inputs_ ? 100.0 * double(reached_[s]) / double(inputs_) : 0.0);
        std::fprintf(stderr, "\n");
    }
    Tally(const Tally&) = delete;
    Tally& operator=(const Tally&) = delete;

    // One input begins.
    void input() { ++inputs_; }
    // The current input reached stage `s` (each stage counted once per input by the caller).
    void reached(std::size_t s) { ++reached_[s]; }

  private:
    std::string harness_;
    std::vector<std::string> stages_;
    std::vector<unsigned long long> reached_;
    unsigned long long inputs_ = 0;
};

}  // namespace pyre::fuzz
