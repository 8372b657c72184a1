// pyre reads POV-Ray's EXRs (the validation's reference images) exactly as
// OpenImageIO does: POV-Ray writes a small scene, both readers load it.
#include "support/external_tool.hpp"
#include "cli_support/image_io.hpp"
#include "support/scratch_dir.hpp"

#include <OpenImageIO/imageio.h>
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace pyre;

TEST_CASE("read_rgb_image reads POV-Ray's +FE half EXRs (RGB and RGBA) as OpenImageIO does",
          "[colour][image][crosscheck][povray]") {
    pyre::test::require_tool("povray", "povray");
    const fs::path dir = pyre::test::scratch_dir("povray_exr");
    std::ofstream(dir / "ball.pov") << "camera { location <0, 0, -3> look_at 0 }\n"
                                       "light_source { <2, 4, -3> color rgb 1 }\n"
                                       "sphere { 0, 1 pigment { color rgb <1, 0.5, 0.2> } }\n"
                                       "background { color rgb <0.1, 0.2, 0.3> }\n";
    for (const char* alpha : {"-UA", "+UA"}) {
        INFO("POV-Ray " << alpha);
        const std::string out = (dir / (std::string("ball") + alpha + ".exr")).string();
        const fs::path log = dir / (std::string("ball") + alpha + ".log");
        const std::string cmd = "povray +I" + (dir / "ball.pov").string() + " +O" + out + " +FE " + alpha +
                                " +W17 +H11 -D -V >'" + log.string() + "' 2>&1";
        const int status = std::system(cmd.c_str());
        if (status != 0) {  // what POV-Ray said, to tell a failure of its own from ours
            std::ifstream in(log);
            std::stringstream said;
            said << in.rdbuf();
            INFO("povray exit status " << status << ":\n" << said.str());
            REQUIRE(status == 0);
        }
        auto in = OIIO::ImageInput::open(out);
        REQUIRE(in);
        const OIIO::ImageSpec spec = in->spec();
        CHECK(spec.format == OIIO::TypeDesc::HALF);
        CHECK(spec.nchannels == (alpha[0] == '+' ? 4 : 3));
        std::vector<float> oiio_rgb(size_t(spec.width * spec.height * 3));
        REQUIRE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, oiio_rgb.data()));
        in->close();
        const Image img = read_rgb_image(out);
        REQUIRE(img.width == 17);
        REQUIRE(img.height == 11);
        CHECK(img.pixels == oiio_rgb);
        // An orange sphere (red > blue) in front of a bluish background (opaque without
        // +UA; transparent, so zero in associated alpha, with it).
        CHECK(img.at(8, 5)[0] > 2.0f * img.at(8, 5)[2]);
        if (alpha[0] == '-') CHECK(img.at(0, 0)[2] > 2.0f * img.at(0, 0)[0]);
        else CHECK(img.at(0, 0)[2] == 0.0f);
    }
}
