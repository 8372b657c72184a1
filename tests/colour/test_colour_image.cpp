// Image output: float EXRs that carry their colour space and metadata, display PNGs
// through the config's view, the black-body preview strip. OpenImageIO (and OpenEXR's
// own header reader) serve as the independent reader and writer: files pyre writes are
// read back with them, files they write are read with pyre.
#include "support/scratch_dir.hpp"
#include "cli_support/blackbody_strip.hpp"
#include "cli_support/image_io.hpp"
#include "pyre/core/error.hpp"
#include "pyre/colour/spectrum.hpp"

#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfStringAttribute.h>
#include <OpenImageIO/imageio.h>
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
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
    Image img(5, 3, 3, "Linear Rec.709 (sRGB)");
    for (size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = float(i) * 0.37f - 2.0f;  // negatives kept
    const std::string path = (dir / "a.exr").string();
    write_exr(path, img, {{"pyre:camera", "default"}, {"pyre:frame", "12"}});
    const Image back = read_rgb_image(path);
    CHECK(back.width == 5);
    CHECK(back.height == 3);
    CHECK(back.pixels == img.pixels);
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
    Image bad(4, 4, 3, "Raw");
    bad.pixels.resize(5);
    CHECK_THROWS_AS(write_exr((dir / "c.exr").string(), bad), Error);
    // Four channels (a spectral render's bands, say) are not RGB.
    const Image four(4, 4, 4, "Raw");
    CHECK_THROWS_WITH(write_exr((dir / "d.exr").string(), four), Catch::Contains("RGB pixels"));
    CHECK_FALSE(fs::exists(dir / "d.exr"));
}

TEST_CASE("PNG: exposure, the Standard view's sRGB curve, clamping only here", "[colour][image]") {
    const fs::path dir = scratch("png");
    const ColourPipeline p = ColourPipeline::embedded_default();
    Image img(4, 1, 3, "scene_linear");
    const float values[4] = {0.09f, 0.5f, -0.3f, 3.0f};
    for (int x = 0; x < 4; ++x) std::fill(img.at(x, 0), img.at(x, 0) + 3, values[x]);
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
    const Image strip = blackbody_strip(p, 2000.0, layout);
    CHECK(strip.width == 1101);  // 800..3000 K in 2 K steps
    CHECK(strip.height == 2 * layout.row_height_px + layout.gap_px);
    const int x2000 = int((2000.0 - 800.0) / 2.0);
    const float* adapted = strip.at(x2000, strip.height - 1);
    for (int c = 0; c < 3; ++c) CHECK(std::abs(adapted[c] - 1.0f) < 1e-5f);  // the white
    const float* plain = strip.at(x2000, 0);
    CHECK(plain[0] == Approx(1.0f));     // red is the largest component
    CHECK(plain[2] < 0.25f);
    // 800 K lies outside sRGB: its linear blue stays negative in the strip.
    CHECK(strip.at(0, 0)[2] < 0.0f);
}

// ---- cross-checks against OpenImageIO ---------------------------------------------------

namespace {

void oiio_write(const std::string& path, const OIIO::ImageSpec& spec, OIIO::TypeDesc in_type, const void* data) {
    auto out = OIIO::ImageOutput::create(path);
    REQUIRE(out);
    REQUIRE(out->open(path, spec));
    REQUIRE(out->write_image(in_type, data));
    REQUIRE(out->close());
}

size_t entries(const fs::path& dir) {
    return size_t(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

// The error's kind and that its message names `path`.
void check_error(const std::function<void()>& f, ErrorKind kind, const std::string& path,
                 const std::string& reason = "") {
    try {
        f();
        FAIL("no pyre::Error thrown for " << path);
    } catch (const Error& e) {
        INFO(e.what());
        CHECK(e.kind() == kind);
        CHECK_THAT(e.what(), Catch::Contains(path) && Catch::Contains(reason));
    }
}

}  // namespace

TEST_CASE("write_exr read by OpenImageIO: float R, G, B bitwise, ZIP, colour-space and metadata attributes",
          "[colour][image][crosscheck]") {
    const fs::path dir = scratch("exr_oiio");
    Image img(7, 4, 3, "ACEScg");
    for (size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = std::ldexp(float(i) - 40.0f, int(i % 9) - 5) / 3.0f;
    // Values an 8- or 16-bit path or a half conversion would not keep.
    img.at(0, 0)[0] = -0.0f;
    img.at(1, 0)[1] = std::numeric_limits<float>::denorm_min();
    img.at(2, 0)[2] = 1.0e30f;
    img.at(3, 0)[0] = std::numeric_limits<float>::infinity();
    img.at(6, 3)[2] = 65504.5f;
    const std::string path = (dir / "render.exr").string();
    write_exr(path, img, {{"pyre:camera", "main"}, {"pyre:step_voxels", "0.5"}});

    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    const OIIO::ImageSpec& spec = in->spec();
    CHECK(spec.width == 7);
    CHECK(spec.height == 4);
    CHECK(spec.x == 0);
    CHECK(spec.y == 0);
    REQUIRE(spec.nchannels == 3);
    CHECK(spec.channelnames == std::vector<std::string>{"R", "G", "B"});
    CHECK(spec.format == OIIO::TypeDesc::FLOAT);
    CHECK(spec.get_string_attribute("compression") == "zip");
    CHECK(spec.get_string_attribute("pyre:colour_space") == "ACEScg");
    CHECK(spec.get_string_attribute("pyre:camera") == "main");
    CHECK(spec.get_string_attribute("pyre:step_voxels") == "0.5");
    std::vector<float> px(img.pixels.size());
    REQUIRE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, px.data()));
    in->close();
    CHECK(std::memcmp(px.data(), img.pixels.data(), px.size() * sizeof(float)) == 0);
    // OIIO reports its own name for oiio:ColorSpace; the header holds pyre's.
    Imf::InputFile header_only(path.c_str());
    const auto* space = header_only.header().findTypedAttribute<Imf::StringAttribute>("oiio:ColorSpace");
    REQUIRE(space);
    CHECK(space->value() == "ACEScg");
    CHECK(entries(dir) == 1);
}

TEST_CASE("write_display_png read by OpenImageIO: 8-bit RGB bytes, row and channel order, text chunks",
          "[colour][image][crosscheck]") {
    const fs::path dir = scratch("png_oiio");
    const ColourPipeline p = ColourPipeline::embedded_default();
    // Top row: black, a mid colour; bottom row: far over white, a distinct colour.
    Image img(2, 2, 3, "scene_linear");
    const float mid[3] = {0.18f, 0.05f, 0.6f};
    const float other[3] = {0.02f, 0.4f, 0.001f};
    std::copy(mid, mid + 3, img.at(1, 0));
    std::fill(img.at(0, 1), img.at(0, 1) + 3, 100.0f);
    std::copy(other, other + 3, img.at(1, 1));
    const double exposure_EV = -0.5;
    const std::string path = (dir / "preview.png").string();
    write_display_png(path, img, p, "", "", exposure_EV, {{"pyre:frame", "3"}});

    // The same OCIO processor applied by hand, then clamp and round to a code value.
    std::vector<float> expected_linear = img.pixels;
    p.display_processor("scene_linear", p.default_display(), p.default_view(p.default_display()), exposure_EV)
        .apply(expected_linear.data(), 4);
    std::vector<int> expected(12);
    for (size_t i = 0; i < 12; ++i)
        expected[i] = int(std::lround(std::clamp(double(expected_linear[i]), 0.0, 1.0) * 255.0));

    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    const OIIO::ImageSpec& spec = in->spec();
    CHECK(spec.width == 2);
    CHECK(spec.height == 2);
    REQUIRE(spec.nchannels == 3);
    CHECK(spec.format == OIIO::TypeDesc::UINT8);
    std::vector<unsigned char> px(12);
    REQUIRE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data()));
    for (size_t i = 0; i < 12; ++i) {
        INFO("byte " << i);
        CHECK(int(px[i]) == expected[i]);
    }
    for (int c = 0; c < 3; ++c) {
        CHECK(px[size_t(c)] == 0);         // black stays 0
        CHECK(px[size_t(6 + c)] == 255);   // 100 × 2^-0.5 is far over the display's white
    }
    // The mid colour's channels differ, so channel order is seen: R > B would be wrong.
    CHECK(px[3] < px[5]);
    CHECK(spec.get_string_attribute("pyre:display") == "sRGB");
    CHECK(spec.get_string_attribute("pyre:view") == "Standard");
    CHECK(std::stod(spec.get_string_attribute("pyre:exposure_EV")) == exposure_EV);
    CHECK(spec.get_string_attribute("pyre:source_colour_space") == "scene_linear");
    CHECK(spec.get_string_attribute("oiio:ColorSpace") == "sRGB / Standard");
    CHECK(spec.get_string_attribute("pyre:frame") == "3");
    in->close();
    // pyre reads its own PNG back as code value / 255.
    const Image back = read_rgb_image(path);
    CHECK(back.colour_space == "sRGB / Standard");
    for (size_t i = 0; i < 12; ++i) CHECK(back.pixels[i] == float(px[i]) / 255.0f);
    CHECK(entries(dir) == 1);
}

TEST_CASE("read_rgb_image: OpenImageIO's half RGBA EXR with an offset data window", "[colour][image][crosscheck]") {
    const fs::path dir = scratch("read_half");
    // POV-Ray's +FE output is half RGBA like this; values exactly representable in half.
    const int w = 3, h = 2;
    OIIO::ImageSpec spec(w, h, 4, OIIO::TypeDesc::HALF);
    spec.x = 5;
    spec.y = -2;
    spec.full_x = 0;
    spec.full_y = -2;
    spec.full_width = 10;
    spec.full_height = 4;
    spec.attribute("compression", "piz");
    std::vector<float> rgba(size_t(w * h * 4));
    for (size_t i = 0; i < rgba.size(); ++i) rgba[i] = (float(i) - 7.0f) * 0.125f;
    for (size_t p = 0; p < size_t(w * h); ++p) rgba[4 * p + 3] = 0.25f;  // alpha, ignored
    rgba[1] = 1024.0f;
    const std::string path = (dir / "povray.exr").string();
    oiio_write(path, spec, OIIO::TypeDesc::FLOAT, rgba.data());

    const Image img = read_rgb_image(path);
    REQUIRE(img.width == w);
    REQUIRE(img.height == h);
    CHECK(img.colour_space.empty());  // no colour-space attribute in the file
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) {
                INFO("pixel " << x << "," << y << " channel " << c);
                CHECK(img.at(x, y)[c] == rgba[size_t(4 * (y * w + x) + c)]);
            }
}

TEST_CASE("read_rgb_image: a float single-channel EXR is grey, and pyre:colour_space is read",
          "[colour][image][crosscheck]") {
    const fs::path dir = scratch("read_grey_exr");
    const float values[4] = {-1.5f, 0.1f, 3.0e7f, 0.333333343f};
    for (const char* name : {"Y", "depth"}) {
        OIIO::ImageSpec spec(2, 2, 1, OIIO::TypeDesc::FLOAT);
        spec.channelnames = {name};
        spec.attribute("pyre:colour_space", "Raw");
        const std::string path = (dir / (std::string(name) + ".exr")).string();
        oiio_write(path, spec, OIIO::TypeDesc::FLOAT, values);
        const Image img = read_rgb_image(path);
        INFO("channel " << name);
        REQUIRE(img.width == 2);
        REQUIRE(img.height == 2);
        CHECK(img.colour_space == "Raw");
        for (int p = 0; p < 4; ++p)
            for (int c = 0; c < 3; ++c) CHECK(img.pixels[size_t(3 * p + c)] == values[p]);
    }
    // Two channels that are neither RGB nor a single grey: refused, naming them.
    OIIO::ImageSpec spec(2, 2, 2, OIIO::TypeDesc::FLOAT);
    spec.channelnames = {"U", "V"};
    const std::string uv = (dir / "uv.exr").string();
    const float uv_values[8] = {};
    oiio_write(uv, spec, OIIO::TypeDesc::FLOAT, uv_values);
    check_error([&] { read_rgb_image(uv); }, ErrorKind::InputFile, uv, "U, V");
}

TEST_CASE("read_rgb_image: OpenImageIO's 16-bit RGB and 8-bit grey / grey+alpha PNGs, no linearisation",
          "[colour][image][crosscheck]") {
    const fs::path dir = scratch("read_png");
    const std::uint16_t wide[6] = {0, 65535, 12345, 1, 32768, 65534};
    OIIO::ImageSpec spec16(2, 1, 3, OIIO::TypeDesc::UINT16);
    spec16.attribute("pyre:colour_space", "Linear Rec.709 (sRGB)");
    const std::string p16 = (dir / "rgb16.png").string();
    oiio_write(p16, spec16, OIIO::TypeDesc::UINT16, wide);
    const Image img16 = read_rgb_image(p16);
    REQUIRE(img16.width == 2);
    REQUIRE(img16.height == 1);
    CHECK(img16.colour_space == "Linear Rec.709 (sRGB)");
    for (size_t i = 0; i < 6; ++i) CHECK(img16.pixels[i] == float(wide[i]) / 65535.0f);

    const std::uint8_t grey[6] = {0, 128, 255, 1, 254, 64};  // 3 × 2
    OIIO::ImageSpec spec8(3, 2, 1, OIIO::TypeDesc::UINT8);
    const std::string p8 = (dir / "grey8.png").string();
    oiio_write(p8, spec8, OIIO::TypeDesc::UINT8, grey);
    const Image img8 = read_rgb_image(p8);
    REQUIRE(img8.width == 3);
    REQUIRE(img8.height == 2);
    for (size_t p = 0; p < 6; ++p)
        for (size_t c = 0; c < 3; ++c) CHECK(img8.pixels[3 * p + c] == float(grey[p]) / 255.0f);

    // Grey + alpha, stored unassociated so that OIIO keeps the grey values: alpha ignored.
    const std::uint8_t grey_alpha[4] = {200, 0, 17, 90};
    OIIO::ImageSpec spec_ga(2, 1, 2, OIIO::TypeDesc::UINT8);
    spec_ga.alpha_channel = 1;
    spec_ga.attribute("oiio:UnassociatedAlpha", 1);
    const std::string pga = (dir / "grey_alpha.png").string();
    oiio_write(pga, spec_ga, OIIO::TypeDesc::UINT8, grey_alpha);
    const Image img_ga = read_rgb_image(pga);
    REQUIRE(img_ga.width == 2);
    for (size_t c = 0; c < 3; ++c) {
        CHECK(img_ga.pixels[c] == 200.0f / 255.0f);
        CHECK(img_ga.pixels[3 + c] == 17.0f / 255.0f);
    }
}

TEST_CASE("read_rgb_image: only EXR and PNG, and missing, foreign or truncated files name the path",
          "[colour][image][crosscheck]") {
    const fs::path dir = scratch("read_bad");
    const std::string txt = (dir / "notes.txt").string();
    std::ofstream(txt) << "not an image\n";
    check_error([&] { read_rgb_image(txt); }, ErrorKind::InputFile, txt, "only EXR and PNG");

    const std::uint8_t rgb[3] = {1, 2, 3};
    const std::string tif = (dir / "frame.tif").string();
    oiio_write(tif, OIIO::ImageSpec(1, 1, 3, OIIO::TypeDesc::UINT8), OIIO::TypeDesc::UINT8, rgb);
    check_error([&] { read_rgb_image(tif); }, ErrorKind::InputFile, tif, "only EXR and PNG");

    const std::string missing = (dir / "missing.exr").string();
    check_error([&] { read_rgb_image(missing); }, ErrorKind::InputFile, missing, "cannot open");

    // Files cut short after their headers: the decoders' errors, not a crash.
    Image img(64, 64, 3, "Raw");
    for (size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = float(i % 251) / 7.0f;
    const ColourPipeline p = ColourPipeline::embedded_default();
    const std::string exr = (dir / "cut.exr").string(), png = (dir / "cut.png").string();
    write_exr(exr, img);
    write_display_png(png, img, p, "sRGB", "Raw", 0.0);
    for (const std::string& path : {exr, png}) {
        fs::resize_file(path, fs::file_size(path) / 2);
        check_error([&] { read_rgb_image(path); }, ErrorKind::InputFile, path, "cannot read");
    }
}

TEST_CASE("failed writes throw OutputFile naming the path and leave no file", "[colour][image]") {
    const fs::path dir = scratch("write_fail");
    const ColourPipeline p = ColourPipeline::embedded_default();
    Image img(8, 8, 3, "scene_linear");
    std::fill(img.pixels.begin(), img.pixels.end(), 0.5f);
    const auto write_both = [&](const std::string& exr, const std::string& png) {
        check_error([&] { write_exr(exr, img); }, ErrorKind::OutputFile, exr);
        check_error([&] { write_display_png(png, img, p); }, ErrorKind::OutputFile, png);
    };

    // Missing directory.
    write_both((dir / "nowhere" / "a.exr").string(), (dir / "nowhere" / "a.png").string());
    CHECK_FALSE(fs::exists(dir / "nowhere"));

    // The target is a directory: the complete temporary cannot be renamed over it and
    // is removed; the directory is left as it was.
    fs::create_directories(dir / "taken.exr");
    fs::create_directories(dir / "taken.png");
    write_both((dir / "taken.exr").string(), (dir / "taken.png").string());
    CHECK(entries(dir) == 2);
    CHECK(fs::is_empty(dir / "taken.exr"));
    CHECK(fs::is_empty(dir / "taken.png"));

    // A directory without write permission (root writes regardless, so only as a user).
    if (::geteuid() != 0) {
        const fs::path locked = dir / "locked";
        fs::create_directories(locked);
        fs::permissions(locked, fs::perms::owner_read | fs::perms::owner_exec);
        write_both((locked / "a.exr").string(), (locked / "a.png").string());
        fs::permissions(locked, fs::perms::owner_all);
        CHECK(fs::is_empty(locked));
    }

    // A PNG text keyword libpng cannot store: refused before anything is left behind.
    const std::string bad_key = (dir / "bad_key.png").string();
    check_error([&] { write_display_png(bad_key, img, p, "", "", 0.0, {{" leading space", "x"}}); },
                ErrorKind::OutputFile, bad_key, "keyword");
    CHECK_FALSE(fs::exists(bad_key));
    CHECK(entries(dir) == 2);
}
