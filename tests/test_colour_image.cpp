// Image output: float EXRs that carry their colour space and metadata, display PNGs
// through the config's view, the black-body preview strip.
#include "scratch_dir.hpp"
#include "blackbody_strip.hpp"
#include "image_io.hpp"
#include "pyre/error.hpp"
#include "pyre/spectrum.hpp"

#include <OpenImageIO/imageio.h>
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <string>

#include <unistd.h>

namespace fs = std::filesystem;
using namespace pyre;

namespace {
fs::path scratch(const std::string& name) { return pyre::test::scratch_dir("image_" + name); }
int srgb_byte(double linear) {
    const double v = linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1 / 2.4) - 0.055;
    return int(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
}
}  // namespace

TEST_CASE("EXR: float RGB, colour space and metadata survive a round trip", "[colour][image]") {
    const fs::path dir = scratch("exr");
    RGBImage img(5, 3, "Linear Rec.709 (sRGB)");
    for (size_t i = 0; i < img.rgb.size(); ++i) img.rgb[i] = float(i) * 0.37f - 2.0f;  // negatives kept
    const std::string path = (dir / "a.exr").string();
    write_exr(path, img, {{"pyre:camera", "default"}, {"pyre:frame", "12"}});
    const RGBImage back = read_rgb_image(path);
    CHECK(back.width == 5);
    CHECK(back.height == 3);
    CHECK(back.rgb == img.rgb);
    CHECK(back.colour_space == "Linear Rec.709 (sRGB)");
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    CHECK(in->spec().format == OIIO::TypeDesc::FLOAT);
    CHECK(in->spec().get_string_attribute("pyre:camera") == "default");
    CHECK(in->spec().get_string_attribute("pyre:frame") == "12");
    CHECK(in->spec().get_string_attribute("pyre:colour_space") == "Linear Rec.709 (sRGB)");
    in->close();
    // Only the file itself: no temporary left.
    CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) == 1);
    CHECK_THROWS_WITH(write_exr((dir / "missing" / "b.exr").string(), img), Catch::Contains("does not exist"));
    RGBImage bad(4, 4, "Raw");
    bad.rgb.resize(5);
    CHECK_THROWS_AS(write_exr((dir / "c.exr").string(), bad), Error);
}

TEST_CASE("PNG: exposure, the Standard view's sRGB curve, clamping only here", "[colour][image]") {
    const fs::path dir = scratch("png");
    const ColourPipeline p = ColourPipeline::embedded_default();
    RGBImage img(4, 1, "scene_linear");
    const float values[4] = {0.09f, 0.5f, -0.3f, 3.0f};
    for (int x = 0; x < 4; ++x) std::fill(img.pixel(x, 0), img.pixel(x, 0) + 3, values[x]);
    const std::string path = (dir / "a.png").string();
    write_display_png(path, img, p, "", "", 1.0, {{"pyre:note", "test"}});
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    std::vector<unsigned char> px(12);
    REQUIRE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data()));
    CHECK(in->spec().get_string_attribute("pyre:view") == "Standard");
    in->close();
    for (int x = 0; x < 4; ++x) {
        INFO("pixel " << x);
        // OCIO's float curve vs the textbook one: at most one code value apart.
        CHECK(std::abs(int(px[size_t(3 * x)]) - srgb_byte(2.0 * double(values[x]))) <= 1);
    }
    CHECK(px[6] == 0);    // negative → 0
    CHECK(px[9] == 255);  // over 1 → 255
    // The Raw view passes values through (then clamps).
    write_display_png((dir / "raw.png").string(), img, p, "sRGB", "Raw", 0.0);
    auto raw = OIIO::ImageInput::open((dir / "raw.png").string());
    REQUIRE(raw->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data()));
    CHECK(px[3] == 128);  // 0.5 × 255 rounded
    raw->close();
    CHECK_THROWS_WITH(write_display_png((dir / "x.png").string(), img, p, "sRGB", "Filmic", 0.0),
                      Catch::Contains("Filmic"));
    CHECK_FALSE(fs::exists(dir / "x.png"));
}

TEST_CASE("black-body strip: unadapted top row, adapted bottom row", "[colour][image]") {
    const ColourPipeline p = ColourPipeline::embedded_default();
    BlackbodyStrip layout;
    const RGBImage strip = blackbody_strip(p, 2000.0, layout);
    CHECK(strip.width == 1101);  // 800..3000 K in 2 K steps
    CHECK(strip.height == 2 * layout.row_height_px + layout.gap_px);
    const int x2000 = int((2000.0 - 800.0) / 2.0);
    const float* adapted = strip.pixel(x2000, strip.height - 1);
    for (int c = 0; c < 3; ++c) CHECK(std::abs(adapted[c] - 1.0f) < 1e-5f);  // the white
    const float* plain = strip.pixel(x2000, 0);
    CHECK(plain[0] == Approx(1.0f));     // red is the largest component
    CHECK(plain[2] < 0.25f);
    // 800 K lies outside sRGB: its linear blue stays negative in the strip.
    CHECK(strip.pixel(0, 0)[2] < 0.0f);
}
