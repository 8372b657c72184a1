// libFuzzer harness: loading an OCIO config (pyre's ColourPipeline, plugin/include/pyre/
// colour/colour_pipeline.hpp) from any bytes: OCIO's YAML parser and pyre's checks of the
// spaces, displays and views it needs. Failures must be pyre::Error (OCIO's exceptions
// are turned into it); anything else is a finding.
#include "fuzz_input_file.hpp"
#include "fuzz_tally.hpp"
#include "pyre/colour/colour_pipeline.hpp"
#include "pyre/core/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static pyre::fuzz::Tally tally("fuzz_ocio_config", {"loaded"});
    tally.input();
    pyre::fuzz::InputFile input(data, size);
    if (!input.ok()) return 0;
    try {
        const pyre::ColourPipeline pipeline = pyre::ColourPipeline::load(input.path());
        (void)pipeline.scene_linear_space();
        tally.reached(0);
    } catch (const pyre::Error&) {
    }
    return 0;
}
