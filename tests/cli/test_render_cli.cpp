// `pyre render` end to end: the EXR holds the C++ API's raw integral; bad input gives
// a clear error, the documented exit code and no output file.
#include "support/scratch_dir.hpp"
#include "cli_support/image_io.hpp"
#include "support/room_fixtures.hpp"
#include "pyre/openvdb/grid_io.hpp"
#include "pyre/render/render.hpp"

#include <catch2/catch.hpp>
#include <openvdb/io/Stream.h>

#include <OpenImageIO/imageio.h>

#include <ImfChannelList.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfStringAttribute.h>
#include <half.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>
#include <sys/wait.h>

namespace fs = std::filesystem;
using namespace pyre;
namespace room = pyre::test::room;

namespace {
fs::path scratch(const std::string& name) { return pyre::test::scratch_dir("render_cli_" + name); }

struct Result {
    int code;
    std::string err;
};

// `binary --quiet args`, its stderr kept.
Result run(const std::string& args, const fs::path& dir, const std::string& binary = PYRE_BINARY) {
    const fs::path err = dir / "stderr.txt";
    const std::string cmd = "'" + binary + "' --quiet " + args + " 2>'" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    std::ifstream in(err);
    std::stringstream ss;
    ss << in.rdbuf();
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, ss.str()};
}

// The largest |a − b| over the pixels, and the largest b (both sizes must agree).
std::pair<double, double> max_difference_and_peak(const std::vector<float>& a, const std::vector<float>& b) {
    REQUIRE(a.size() == b.size());
    double worst = 0.0, peak = 0.0;
    for (std::size_t k = 0; k < b.size(); ++k) {
        worst = std::max(worst, double(std::abs(a[k] - b[k])));
        peak = std::max(peak, double(b[k]));
    }
    return {worst, peak};
}

// A small emitter + absorber; `with_emission` false leaves only density.
std::string write_volume(const fs::path& dir, const std::string& name, bool with_emission, bool empty = false,
                         float emission_scale = 1.0f) {
    initialize_vdb();
    auto emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    emission->setName("emission");
    auto density = openvdb::FloatGrid::create(0.0f);
    density->setName("density");
    const auto xform = openvdb::math::Transform::createLinearTransform(0.05);
    emission->setTransform(xform);
    density->setTransform(xform->copy());
    if (!empty)
        for (int x = 0; x < 12; ++x)
            for (int y = 0; y < 16; ++y)
                for (int z = 0; z < 12; ++z) {
                    const float g = float((x + 1) * (12 - x) * (y + 1) * (16 - y)) / 2000.0f;
                    const float e = emission_scale * g;
                    emission->tree().setValue(openvdb::Coord(x, y, z), openvdb::Vec3s(e, 0.5f * e, 0.2f * e));
                    density->tree().setValue(openvdb::Coord(x, y, z), 0.3f * g);
                }
    const std::string path = (dir / name).string();
    openvdb::GridCPtrVec grids{density};
    if (with_emission) grids.push_back(emission);
    write_vdb_atomic(path, grids, openvdb::MetaMap());
    return path;
}
}  // namespace

TEST_CASE("pyre render writes the raw integral to EXR and a PNG view", "[render][cli]") {
    const fs::path dir = scratch("ok");
    const std::string vdb = write_volume(dir, "v.vdb", true);
    const std::string exr = (dir / "out.exr").string();
    const Result r = run("render '" + vdb + "' -o '" + exr +
                             "' --width 40 --height 30 --eye 1.5,0.6,2.0 --look-at 0.27,0.37,0.27 --fov 35",
                         dir);
    INFO(r.err);
    REQUIRE(r.code == 0);
    const Image img = read_rgb_image(exr);
    REQUIRE(img.width == 40);
    REQUIRE(img.height == 30);
    const GridMedium m = GridMedium::load(vdb, MediumOptions{});
    const Image ref = render(m, Camera(Vec3(1.5, 0.6, 2.0), Vec3(0.27, 0.37, 0.27), Vec3(0, 1, 0), 35, 40, 30),
                             RenderSettings{});
    const auto [worst, peak] = max_difference_and_peak(img.pixels, ref.pixels);
    CHECK(peak > 0.0);
    CHECK(worst <= 1e-6 * peak);  // float EXR: the same numbers

    // PNG through the display view, frame patterns, default camera.
    const Result png = run("render '" + vdb + "' -o '" + (dir / "out.png").string() + "' --width 32 --height 32 --exposure 1", dir);
    INFO(png.err);
    CHECK(png.code == 0);
    CHECK(fs::file_size(dir / "out.png") > 100);
    write_volume(dir, "seq.0001.vdb", true);
    write_volume(dir, "seq.0002.vdb", true);
    const Result seq = run("render '" + (dir / "seq.####.vdb").string() + "' -o '" + (dir / "img.####.exr").string() +
                               "' --frames 1-2 --width 16 --height 16 --mode rgb --walls mean-point",
                           dir);
    INFO(seq.err);
    CHECK(seq.code == 0);
    CHECK(fs::exists(dir / "img.0001.exr"));
    CHECK(fs::exists(dir / "img.0002.exr"));
}

TEST_CASE("pyre render rejects bad input with a clear error and no output", "[render][cli][errors]") {
    const fs::path dir = scratch("bad");
    const std::string good = write_volume(dir, "good.vdb", true);
    const std::string no_emission = write_volume(dir, "density_only.vdb", false);
    const std::string empty = write_volume(dir, "empty.vdb", true, true);
    const std::string out = (dir / "out.exr").string();
    struct Case {
        std::string args;
        int code;
        std::string message;
    };
    const std::vector<Case> cases{
        {"'" + no_emission + "' -o '" + out + "'", 3, "no grid named 'emission'"},
        {"'" + (dir / "missing.vdb").string() + "' -o '" + out + "'", 3, "no such file"},
        {"'" + good + "' -o '" + out + "' --step 0", 2, "--step"},
        {"'" + good + "' -o '" + out + "' --step -0.1", 2, "--step"},
        {"'" + good + "' -o '" + out + "' --width 100000 --height 100000", 2, "--width"},
        {"'" + good + "' -o '" + out + "' --width 0", 2, "--width"},
        {"'" + empty + "' -o '" + out + "' --eye 0.1,0.1,0.1", 3, "no active voxels"},
        {"'" + good + "' -o '" + (dir / "out.png").string() + "' --view NoSuchView", 2, "--view 'NoSuchView'"},
        {"'" + good + "' -o '" + (dir / "out.jpg").string() + "'", 2, ".exr or .png"},
        {"'" + good + "' -o '" + out + "' --quadrature simpson", 2, "--quadrature"},
        {"'" + good + "' -o '" + out + "' --mode spectral", 3, "temperature"},
        {"'" + good + "' -o '" + out + "' --eye 1,2", 2, "--eye"},
        {"'" + good + "' -o '" + (dir / "out.png").string() + "' --exposure bright", 2, "--exposure 'bright'"},
        {"'" + good + "' -o '" + out + "' --exposure 2EV", 2, "--exposure '2EV'"},
        {"'" + good + "' -o '" + out + "' --walls sometimes", 2, "--walls"},
        {"'" + good + "' -o '" + out + "' --wall-albedo nan", 2, "--wall-albedo"},
        // Checked without --walls too (they used to pass unchecked when walls were off).
        {"'" + good + "' -o '" + out + "' --wall-albedo 2", 2, "--wall-albedo: '2': expected a number in [0, 1]"},
        {"'" + good + "' -o '" + out + "' --wall-opening 0", 2, "--wall-opening: '0': expected a number in (0, 2)"},
        {"'" + good + "' -o '" + out + "' --wavelengths 600-500", 2, "--wavelengths '600-500'"},
        {"'" + good + "' -o '" + out + "' --sigma-a-per-density -1", 2, "expected a number >= 0"},
        {"'" + good + "' -o '" + out + "' --walls tree --wall-attenuate", 2, "--walls exact"},
        {"'" + good + "' -o '" + (dir / "nodir" / "x.exr").string() + "'", 4, "does not exist"},
    };
    for (const Case& c : cases) {
        const Result r = run("render " + c.args, dir);
        INFO("pyre render " << c.args << "\n" << r.err);
        CHECK(r.code == c.code);
        CHECK(r.err.find(c.message) != std::string::npos);
        CHECK_FALSE(fs::exists(out));
        CHECK_FALSE(fs::exists(dir / "out.png"));
    }
    // No temporary files left beside the outputs either.
    for (const auto& e : fs::directory_iterator(dir))
        CHECK(e.path().filename().string().find(".tmp") == std::string::npos);
}

TEST_CASE("pyre render resamples grids on two lattices and reads stream files through the OpenVDB module",
          "[render][cli]") {
    // Density at twice emission's voxel size: pyre's decoder resamples it onto the
    // emission's lattice; the image is the same as a render of the medium OpenVDB reads
    // in this process.
    initialize_vdb();
    const fs::path dir = scratch("fallback");
    auto emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    emission->setName("emission");
    emission->setTransform(openvdb::math::Transform::createLinearTransform(0.05));
    auto density = openvdb::FloatGrid::create(0.0f);
    density->setName("density");
    density->setTransform(openvdb::math::Transform::createLinearTransform(0.1));
    for (int x = 0; x < 12; ++x)
        for (int y = 0; y < 16; ++y)
            for (int z = 0; z < 12; ++z) {
                const float g = float((x + 1) * (12 - x) * (y + 1) * (16 - y)) / 2000.0f;
                emission->tree().setValue(openvdb::Coord(x, y, z), openvdb::Vec3s(g, 0.5f * g, 0.2f * g));
                density->tree().setValue(openvdb::Coord(x / 2, y / 2, z / 2), 0.3f * g);
            }
    const std::string vdb = (dir / "mixed.vdb").string();
    write_vdb_atomic(vdb, {density, emission}, openvdb::MetaMap());
    const GridMedium m = medium_from_openvdb(read_vdb(vdb), MediumOptions{});
    const Image ref = render(m, default_camera(m.bounds(), 24, 20), RenderSettings{});
    const auto require_reference_image = [&](const std::string& input, const std::string& name) {
        const std::string exr = (dir / (name + ".exr")).string();
        // Not --quiet: render's notes are read below.
        const std::string cmd = "'" + std::string(PYRE_BINARY) + "' render '" + input + "' -o '" + exr +
                                "' --width 24 --height 20 2>'" + (dir / "notes.txt").string() + "'";
        const int status = std::system(cmd.c_str());
        std::ifstream notes(dir / "notes.txt");
        std::stringstream text;
        text << notes.rdbuf();
        const Result r{WIFEXITED(status) ? WEXITSTATUS(status) : -1, text.str()};
        INFO(r.err);
        REQUIRE(r.code == 0);
        const auto [worst, peak] = max_difference_and_peak(read_rgb_image(exr).pixels, ref.pixels);
        CHECK(peak > 0.0);
        CHECK(worst <= 1e-6 * peak);
        return r.err;
    };
    CHECK(require_reference_image(vdb, "mixed").find("OpenVDB") == std::string::npos);

    // The same grids written to a stream (no grid offsets, which the decoder needs):
    // read through the module, and render says so.
    const std::string stream_path = (dir / "stream.vdb").string();
    {
        std::ofstream os(stream_path, std::ios::binary);
        openvdb::io::Stream(os).write({density, emission});
    }
    const std::string err = require_reference_image(stream_path, "stream");
    CHECK(err.find(stream_path + ": a file written to a stream (no grid offsets), read through OpenVDB") !=
          std::string::npos);
}

TEST_CASE("pyre lists every subcommand and says so when its OpenVDB module is missing",
          "[cli][errors]") {
    const fs::path dir = scratch("module");
    const Result help = run("--help >'" + (dir / "help.txt").string() + "'", dir);
    CHECK(help.code == 0);
    std::ifstream in(dir / "help.txt");
    std::stringstream ss;
    ss << in.rdbuf();
    for (const char* name : {"render", "bake", "simulate", "export", "validate"})
        CHECK(ss.str().find(std::string("  ") + name + " ") != std::string::npos);

    // A copy of the executable without its module: render still works, the rest fails
    // with exit 6 naming the module.
    const fs::path lone = dir / "pyre";
    fs::copy_file(PYRE_BINARY, lone);
    fs::permissions(lone, fs::perms::owner_all);
    const std::string vdb = write_volume(dir, "v.vdb", true);
    CHECK(run("render '" + vdb + "' -o '" + (dir / "a.exr").string() + "' --width 8 --height 8", dir,
              lone.string())
              .code == 0);
    const Result bake = run("bake '" + vdb + "' -o '" + (dir / "b.vdb").string() + "'", dir, lone.string());
    CHECK(bake.code == 6);
    CHECK(bake.err.find("pyre-openvdb.so") != std::string::npos);
}

TEST_CASE("pyre render --half writes 16-bit EXR channels, each value the float rounded to nearest",
          "[render][cli]") {
    const fs::path dir = scratch("half");
    const std::string vdb = write_volume(dir, "v.vdb", true);
    const std::string full = (dir / "float.exr").string(), half = (dir / "half.exr").string();
    const std::string view = "' --width 40 --height 30 --eye 1.5,0.6,2.0 --look-at 0.27,0.37,0.27";
    REQUIRE(run("render '" + vdb + "' -o '" + full + view, dir).code == 0);
    const Result r = run("render '" + vdb + "' -o '" + half + view + " --half", dir);
    INFO(r.err);
    REQUIRE(r.code == 0);
    {
        Imf::InputFile in(half.c_str());
        for (const char* name : {"R", "G", "B", "A"}) {
            const Imf::Channel* c = in.header().channels().findChannel(name);
            REQUIRE(c != nullptr);
            CHECK(c->type == Imf::HALF);
        }
    }
    {
        // A = 1 - transmittance: 0 where the rays miss the volume, below 1 through it
        // (the volume is not opaque), the same in half as in float.
        auto in = OIIO::ImageInput::open(full);
        REQUIRE(in);
        REQUIRE(in->spec().nchannels == 4);
        CHECK(in->spec().channel_name(3) == "A");
        std::vector<float> rgba(std::size_t(40) * 30 * 4);
        REQUIRE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, rgba.data()));
        in->close();
        float max_alpha = 0.0f;
        long background = 0;
        for (std::size_t p = 0; p < rgba.size(); p += 4) {
            const float a = rgba[p + 3];
            REQUIRE(a >= 0.0f);
            REQUIRE(a < 1.0f);
            max_alpha = std::max(max_alpha, a);
            if (rgba[p] == 0.0f && rgba[p + 1] == 0.0f && rgba[p + 2] == 0.0f) background += a == 0.0f;
        }
        CHECK(max_alpha > 0.1f);
        CHECK(background > 0);
    }
    const Image f = read_rgb_image(full), h = read_rgb_image(half);
    REQUIRE(f.pixels.size() == h.pixels.size());
    long mismatches = 0;
    double peak = 0.0;
    for (std::size_t k = 0; k < f.pixels.size(); ++k) {
        mismatches += float(Imath::half(f.pixels[k])) != h.pixels[k];
        peak = std::max(peak, double(f.pixels[k]));
    }
    CHECK(peak > 0.0);
    CHECK(mismatches == 0);
}

namespace {
std::string png_text(const fs::path& path, const std::string& key) {
    auto in = OIIO::ImageInput::open(path.string());
    REQUIRE(in);
    const std::string value = in->spec().get_string_attribute(key);
    in->close();
    return value;
}

double srgb_decode(double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); }

// Σ Y² / Σ Y of a linear Rec.709 image (display_exposure.hpp's meter, written out again).
std::pair<double, double> luminance_sums(const Image& img) {
    double sum = 0.0, sum2 = 0.0;
    for (std::size_t k = 0; k + 2 < img.pixels.size(); k += 3) {
        const double Y = 0.2126 * double(img.pixels[k]) + 0.7152 * double(img.pixels[k + 1]) +
                         0.0722 * double(img.pixels[k + 2]);
        if (Y > 0.0) sum += Y, sum2 += Y * Y;
    }
    return {sum, sum2};
}
}  // namespace

TEST_CASE("pyre render PNG sequences get one metered exposure: frames keep their brightness ratio",
          "[render][cli][exposure]") {
    const fs::path dir = scratch("exposure");
    write_volume(dir, "seq.0001.vdb", true);
    write_volume(dir, "seq.0002.vdb", true, false, 4.0f);  // the same fire, 4x the emission
    const std::string size = " --width 48 --height 40";
    const Result seq = run("render '" + (dir / "seq.####.vdb").string() + "' -o '" + (dir / "img.####.png").string() +
                               "' --frames 1-2" + size, dir);
    INFO(seq.err);
    REQUIRE(seq.code == 0);
    // Each frame alone, and the raw integrals (48x40 is below the 128 px preview size,
    // so the meter saw exactly these images).
    for (int f : {1, 2}) {
        const std::string in = (dir / ("seq.000" + std::to_string(f) + ".vdb")).string();
        REQUIRE(run("render '" + in + "' -o '" + (dir / ("alone" + std::to_string(f) + ".png")).string() + "'" + size, dir).code == 0);
        REQUIRE(run("render '" + in + "' -o '" + (dir / ("raw" + std::to_string(f) + ".exr")).string() + "'" + size, dir).code == 0);
    }
    const double ev1 = std::stod(png_text(dir / "img.0001.png", "pyre:exposure_EV"));
    const double ev2 = std::stod(png_text(dir / "img.0002.png", "pyre:exposure_EV"));
    CHECK(ev1 == ev2);  // one exposure for the sequence
    CHECK(png_text(dir / "img.0001.png", "pyre:view") == "Tone mapped");
    CHECK_THAT(png_text(dir / "img.0002.png", "pyre:exposure"), Catch::StartsWith("auto: "));
    // The meter's definition: log2(1 / (Σ Y² / Σ Y)) over both frames' raw integrals.
    const auto [s1, q1] = luminance_sums(read_rgb_image((dir / "raw1.exr").string()));
    const auto [s2, q2] = luminance_sums(read_rgb_image((dir / "raw2.exr").string()));
    CHECK(ev1 == Approx(std::log2((s1 + s2) / (q1 + q2))).margin(1e-4));
    // Alone, each frame is metered by itself: 4x brighter, exactly 2 EV less.
    const double alone1 = std::stod(png_text(dir / "alone1.png", "pyre:exposure_EV"));
    const double alone2 = std::stod(png_text(dir / "alone2.png", "pyre:exposure_EV"));
    CHECK(alone1 == Approx(std::log2(s1 / q1)).margin(1e-4));
    CHECK(alone1 - alone2 == Approx(2.0).margin(1e-4));
    // On screen the sequence keeps the 4x: undo the sRGB curve and the view's soft clip
    // V' = V/sqrt(1 + V^2) on the largest component (these pixels are all positive),
    // where 8 bits resolve it (frame 1 at least 40/255, frame 2's V' at most 0.6).
    const Image a = read_rgb_image((dir / "img.0001.png").string());
    const Image b = read_rgb_image((dir / "img.0002.png").string());
    REQUIRE(a.pixels.size() == b.pixels.size());
    std::vector<double> ratios;
    for (std::size_t k = 0; k + 2 < a.pixels.size(); k += 3) {
        const double va = srgb_decode(std::max({a.pixels[k], a.pixels[k + 1], a.pixels[k + 2]}));
        const double vb = srgb_decode(std::max({b.pixels[k], b.pixels[k + 1], b.pixels[k + 2]}));
        if (a.pixels[k] < 40.0f / 255.0f || vb > 0.6) continue;
        ratios.push_back((vb / std::sqrt(1.0 - vb * vb)) / (va / std::sqrt(1.0 - va * va)));
    }
    INFO(ratios.size() << " pixels compared");
    REQUIRE(ratios.size() >= 20);
    std::sort(ratios.begin(), ratios.end());
    CHECK(ratios[ratios.size() / 2] == Approx(4.0).epsilon(0.03));
    // A metering pass of its own (--exposure-memory 0: nothing held) gives the same PNGs.
    const Result pass = run("render '" + (dir / "seq.####.vdb").string() + "' -o '" +
                                (dir / "pass.####.png").string() + "' --frames 1-2 --exposure-memory 0" + size, dir);
    INFO(pass.err);
    REQUIRE(pass.code == 0);
    for (int f : {1, 2}) {
        const std::string n = "000" + std::to_string(f) + ".png";
        CHECK(read_rgb_image((dir / ("pass." + n)).string()).pixels == read_rgb_image((dir / ("img." + n)).string()).pixels);
        CHECK(png_text(dir / ("pass." + n), "pyre:exposure_EV") == png_text(dir / ("img." + n), "pyre:exposure_EV"));
    }
    // Frames rendered alone would flicker: there the ratio is ~1 instead.
    const Image a1 = read_rgb_image((dir / "alone1.png").string());
    const Image b1 = read_rgb_image((dir / "alone2.png").string());
    double diff = 0.0;
    for (std::size_t k = 0; k < a1.pixels.size(); ++k) diff = std::max(diff, double(std::abs(a1.pixels[k] - b1.pixels[k])));
    CHECK(diff <= 1.5 / 255.0);
}

TEST_CASE("pyre render meters a fire smaller than a preview pixel at the output's size", "[render][cli][exposure]") {
    // The built-in fire 400 m away: about 0.4 preview pixels across at 128 px, 3 at 1024.
    const fs::path dir = scratch("exposure_tiny");
    REQUIRE(run("-q bake builtin:fire -o '" + (dir / "fire.vdb").string() + "'", dir).code == 0);
    const std::string view = " --width 1024 --height 1024 --eye 0,0.5,400 --fov 40";
    const Result png = run("render '" + (dir / "fire.vdb").string() + "' -o '" + (dir / "far.png").string() + "'" + view, dir);
    INFO(png.err);
    REQUIRE(png.code == 0);
    CHECK_THAT(png.err, !Catch::Contains("nothing emits"));
    // The exposure is the meter's definition over the full-size raw integral.
    REQUIRE(run("render '" + (dir / "fire.vdb").string() + "' -o '" + (dir / "far.exr").string() + "'" + view, dir).code == 0);
    const auto [sum_Y, sum_Y2] = luminance_sums(read_rgb_image((dir / "far.exr").string()));
    REQUIRE(sum_Y2 > 0.0);
    CHECK(std::stod(png_text(dir / "far.png", "pyre:exposure_EV")) == Approx(std::log2(sum_Y / sum_Y2)).margin(1e-4));
}

TEST_CASE("pyre render --exposure: EV given applies to PNG and EXR, auto leaves EXR raw",
          "[render][cli][exposure]") {
    const fs::path dir = scratch("exposure_given");
    const std::string vdb = write_volume(dir, "v.vdb", true);
    const std::string size = " --width 24 --height 20";
    REQUIRE(run("render '" + vdb + "' -o '" + (dir / "raw.exr").string() + "'" + size, dir).code == 0);
    REQUIRE(run("render '" + vdb + "' -o '" + (dir / "auto.exr").string() + "' --exposure auto" + size, dir).code == 0);
    REQUIRE(run("render '" + vdb + "' -o '" + (dir / "plus1.exr").string() + "' --exposure 1" + size, dir).code == 0);
    REQUIRE(run("render '" + vdb + "' -o '" + (dir / "plus1.png").string() + "' --exposure 1 --view Standard" + size, dir).code == 0);
    const Image raw = read_rgb_image((dir / "raw.exr").string());
    const Image autoexr = read_rgb_image((dir / "auto.exr").string());
    const Image plus1 = read_rgb_image((dir / "plus1.exr").string());
    CHECK(autoexr.pixels == raw.pixels);  // auto is for display output only
    double peak = 0.0;
    long wrong = 0;
    for (std::size_t k = 0; k < raw.pixels.size(); ++k) {
        wrong += plus1.pixels[k] != 2.0f * raw.pixels[k];
        peak = std::max(peak, double(raw.pixels[k]));
    }
    CHECK(peak > 0.0);
    CHECK(wrong == 0);
    CHECK(png_text(dir / "plus1.png", "pyre:exposure_EV") == "1");
    CHECK(png_text(dir / "plus1.png", "pyre:exposure") == "given");
    CHECK(png_text(dir / "plus1.png", "pyre:view") == "Standard");
    // The Standard view at +1 EV: the sRGB curve of 2x the raw integral.
    const Image png = read_rgb_image((dir / "plus1.png").string());
    long off = 0;
    for (std::size_t k = 0; k < raw.pixels.size(); ++k) {
        const double lin = std::clamp(2.0 * double(raw.pixels[k]), 0.0, 1.0);
        const double enc = lin <= 0.0031308 ? 12.92 * lin : 1.055 * std::pow(lin, 1 / 2.4) - 0.055;
        off += std::abs(std::lround(enc * 255.0) - std::lround(double(png.pixels[k]) * 255.0)) > 1;
    }
    CHECK(off == 0);
}

namespace {
// The string attribute `name` of an EXR header; empty when there is none.
std::string exr_string_attribute(const std::string& path, const char* name) {
    Imf::InputFile file(path.c_str());
    const auto* a = file.header().findTypedAttribute<Imf::StringAttribute>(name);
    return a ? a->value() : std::string();
}

// Which pixels hold any light.
std::vector<bool> lit_pixels(const Image& image) {
    std::vector<bool> lit(static_cast<std::size_t>(image.width) * image.height, false);
    for (std::size_t p = 0; p < lit.size(); ++p)
        for (int c = 0; c < image.channels; ++c)
            lit[p] = lit[p] || image.pixels[p * static_cast<std::size_t>(image.channels) + c] != 0.0f;
    return lit;
}
}  // namespace

TEST_CASE("pyre render puts the walls on the file's simulation domain: the room stays put across frames",
          "[render][cli][walls]") {
    const fs::path dir = scratch("room");
    // Two frames of a fire that moves and grows nothing alike, in the same 1 x 2 x 1 m
    // domain, and a third without the domain (another tool's file).
    room::write_point_fire((dir / "fire.0001.vdb").string(), {4, 3, 6}, room::domain_metadata(room::domain_m));
    room::write_point_fire((dir / "fire.0002.vdb").string(), {15, 30, 12}, room::domain_metadata(room::domain_m));
    room::write_point_fire((dir / "other.vdb").string(), {15, 30, 12});
    // Default camera, each frame rendered on its own (as a farm would).
    const auto render_one = [&](const std::string& in, const std::string& out) {
        const Result r = run("render '" + (dir / in).string() + "' -o '" + (dir / out).string() +
                                 "' --width 48 --height 64 --walls exact --wall-faces all",
                             dir);
        INFO(r.err);
        REQUIRE(r.code == 0);
        return read_rgb_image((dir / out).string());
    };
    const Image a = render_one("fire.0001.vdb", "a.exr");
    const Image b = render_one("fire.0002.vdb", "b.exr");
    const Image c = render_one("other.vdb", "c.exr");
    // With every face lit, the lit pixels are exactly those that see the room: the
    // same in both frames (the default camera frames the room, not the fire).
    const auto lit_a = lit_pixels(a), lit_b = lit_pixels(b), lit_c = lit_pixels(c);
    CHECK(lit_a == lit_b);
    const long room_pixels = std::count(lit_a.begin(), lit_a.end(), true);
    CHECK(room_pixels > long(lit_a.size()) / 4);
    CHECK(room_pixels < long(lit_a.size()));
    // Without the domain the room is the active box: one voxel, framed alone.
    CHECK(lit_c != lit_a);
    const std::string box_a = exr_string_attribute((dir / "a.exr").string(), "pyre:wall_box");
    CHECK(box_a == "simulation domain (0, 0, 0)-(1, 2, 1) m");
    CHECK(exr_string_attribute((dir / "b.exr").string(), "pyre:wall_box") == box_a);
    CHECK(exr_string_attribute((dir / "c.exr").string(), "pyre:wall_box").rfind("active box (0.725, 1.475, 0.575)", 0) == 0);

    // Not quiet: the log says which box the walls are on.
    const fs::path log = dir / "log.txt";
    const std::string cmd = "'" + std::string(PYRE_BINARY) + "' render '" + (dir / "other.vdb").string() + "' -o '" +
                            (dir / "d.exr").string() + "' --width 8 --height 8 --walls tree 2>'" + log.string() + "'";
    REQUIRE(std::system(cmd.c_str()) == 0);
    std::ifstream in(log);
    std::stringstream text;
    text << in.rdbuf();
    CHECK_THAT(text.str(), Catch::Contains("walls (tree) on the active box (") &&
                               Catch::Contains("(the file records no simulation domain)"));
}

TEST_CASE("pyre render --wall-faces with ceiling lights the ceiling by the inverse-square law",
          "[render][cli][walls]") {
    const fs::path dir = scratch("ceiling");
    const std::array<int, 3> hot{10, 6, 10};  // (0.5, 0.3, 0.5) m
    const std::string vdb = (dir / "fire.vdb").string();
    room::write_point_fire(vdb, hot, room::domain_metadata(room::domain_m));
    // From inside the room, halfway up, looking up at the ceiling.
    const Vec3 eye(0.5, 1.0, 0.9), look(0.5, 2.0, 0.5);
    const int W = 40, H = 40;
    const auto render_faces = [&](const std::string& faces, const std::string& out) {
        const Result r = run("render '" + vdb + "' -o '" + (dir / out).string() +
                                 "' --width 40 --height 40 --eye 0.5,1.0,0.9 --look-at 0.5,2.0,0.5 --fov 50"
                                 " --walls exact --wall-albedo 0.8 --wall-faces " + faces,
                             dir);
        INFO(r.err);
        REQUIRE(r.code == 0);
        return read_rgb_image((dir / out).string());
    };
    const Image without = render_faces("floor,sides", "without.exr");
    const Image with = render_faces("floor,sides,ceiling", "with.exr");
    // Every pixel whose ray leaves the room through the ceiling gains exactly the
    // Lambertian reflection albedo·I·cosθ/(π r²) of the point source; no other changes.
    const Camera camera(eye, look, Vec3(0, 1, 0), 50, W, H);
    const Vec3 src = room::source_m(hot);
    int ceiling_pixels = 0, wrong = 0;
    double gain_min = 1e30, gain_max = 0.0;
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            const Ray ray = camera.pixel_ray(i, j);
            const BoxHit hit = intersect(ray, room::domain_m);
            const double gain = double(with.at(i, j)[0]) - double(without.at(i, j)[0]);
            if (hit.hit && hit.leaves_box && hit.exit_face == BoxFace::YHigh) {
                ++ceiling_pixels;
                const double expected = room::wall_radiance(0.8, room::intensity(0), src, ray.at(hit.t_exit),
                                                            room::inward_normal(BoxFace::YHigh));
                if (!(std::abs(gain - expected) <= 1e-4 * expected)) ++wrong;
                gain_min = std::min(gain_min, gain);
                gain_max = std::max(gain_max, gain);
                CHECK(without.at(i, j)[0] == 0.0f);  // dark before
            } else if (gain != 0.0) {
                ++wrong;
            }
        }
    INFO("ceiling gain per unit emission: " << gain_min << " to " << gain_max);
    CHECK(ceiling_pixels > W * H / 2);
    CHECK(wrong == 0);
    // 0.8 · 5e-3 W/sr / (π · 1.7²) straight above the source, less off to the sides.
    const double straight_above = 0.8 * room::intensity(0) / (constants::pi * 1.7 * 1.7);
    CHECK(gain_max <= straight_above * (1.0 + 1e-4));
    CHECK(gain_max > 0.5 * straight_above);
}
