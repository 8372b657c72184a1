// libFuzzer harness: pyre's VDB decoder (plugin/src/io/vdb_decoder.hpp) on any bytes. It
// lists the file, and for every grid finds the active box, verifies every block (what
// `pyre bake` runs before OpenVDB reads a file) and decodes up to 32^3 voxels densely.
// Errors are exceptions; anything else (a crash, a sanitizer report) is a finding.
#include "fuzz_input_file.hpp"
#include "fuzz_tally.hpp"
#include "io/vdb_decoder.hpp"

#include <algorithm>
#include <exception>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static pyre::fuzz::Tally tally("fuzz_vdb_decoder", {"opened", "a grid verified", "a grid decoded"});
    tally.input();
    pyre::fuzz::InputFile input(data, size);
    if (!input.ok()) return 0;
    bool verified = false, decoded = false;
    try {
        const pyre::detail::VdbDecoder decoder(input.path());
        tally.reached(0);
        for (const auto& grid : decoder.grids()) {
            try {
                decoder.verify(grid);
                if (!verified) tally.reached(1);
                verified = true;
                const pyre::detail::VdbIndexBox box = decoder.active_box(grid);
                if (box.empty()) continue;
                std::array<int, 3> n{};
                for (int a = 0; a < 3; ++a)
                    n[a] = int(std::min<long long>(32, (long long)box.max[a] - box.min[a] + 1));
                const int nc = grid.value_type == "vec3s" ? 3 : 1;
                std::vector<float> dense(std::size_t(n[0]) * std::size_t(n[1]) * std::size_t(n[2]) * std::size_t(nc));
                decoder.fill(grid, box.min, n, dense.data(), std::size_t(nc), 0, 1.0f);
                if (!decoded) tally.reached(2);
                decoded = true;
            } catch (const std::exception&) {
            }
        }
    } catch (const std::exception&) {
    }
    return 0;
}
