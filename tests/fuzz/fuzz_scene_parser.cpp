// libFuzzer harness: the scene parser (standalone/scene/scene_file.hpp) on any text. A
// scene that parses must write back (scene_to_toml) to text that parses to the same
// scene: a write-back that does not parse or differs is a finding like a crash.
#include "fuzz_tally.hpp"
#include "pyre/core/error.hpp"
#include "scene/scene_file.hpp"

#include <cstdlib>
#include <exception>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static pyre::fuzz::Tally tally("fuzz_scene_parser", {"parsed"});
    tally.input();
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    pyre::sim::Scene scene;
    try {
        scene = pyre::sim::parse_scene(text, "fuzz.toml");
    } catch (const pyre::Error&) {
        return 0;  // rejected with pyre's error: the expected outcome for most inputs
    }
    tally.reached(0);
    // Accepted: what pyre writes back must parse (an exception escaping here is a
    // finding) and write back the same.
    const std::string written = pyre::sim::scene_to_toml(scene);
    const pyre::sim::Scene again = pyre::sim::parse_scene(written, "written.toml");
    if (pyre::sim::scene_to_toml(again) != written) std::abort();
    return 0;
}
