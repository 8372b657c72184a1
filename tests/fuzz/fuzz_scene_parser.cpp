// libFuzzer harness: the scene parser (standalone/sim/scene_file.hpp) on any text. A
// scene that parses must write back (scene_to_toml) to text that parses to the same
// scene: a mismatch aborts, a finding like a crash.
#include "pyre/core/error.hpp"
#include "scene/scene_file.hpp"

#include <cstdlib>
#include <exception>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    try {
        const pyre::sim::Scene scene = pyre::sim::parse_scene(text, "fuzz.toml");
        const std::string written = pyre::sim::scene_to_toml(scene);
        const pyre::sim::Scene again = pyre::sim::parse_scene(written, "written.toml");
        if (pyre::sim::scene_to_toml(again) != written) std::abort();
    } catch (const pyre::Error&) {
    }
    return 0;
}
