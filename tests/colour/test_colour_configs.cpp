// Files baked with one OCIO config and rendered with another (docs/colour.md, "Files
// from another config"): pyre's config against Blender 3.4's own (Debian's `blender`),
// through the interchange roles both define; the role fallback for a config that cannot
// be read; --source-space.
#include "pyre/colour/colour_pipeline.hpp"
#include "support/external_tool.hpp"
#include "support/scratch_dir.hpp"

#include <catch2/catch.hpp>

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <vector>

namespace fs = std::filesystem;
using pyre::ColourPipeline;

namespace {

const std::string blender_config = "/usr/share/blender/datafiles/colormanagement/config.ocio";

ColourPipeline blender() {
    if (!fs::exists(blender_config))
        pyre::test::skip_test(blender_config + " is missing (apt-get install blender, or scripts/install-deps.sh)");
    return ColourPipeline::from_file(blender_config);
}

struct Run {
    int code;
    std::string err;
};

Run run_pyre(const fs::path& dir, const std::string& args, const std::string& ocio = "") {
    const fs::path err = dir / "err.txt";
    const std::string env = ocio.empty() ? "env -u OCIO" : "env OCIO='" + ocio + "'";
    const std::string cmd = "cd '" + dir.string() + "' && " + env + " '" + PYRE_BINARY + "' --threads 2 " + args +
                            " 2>'" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    std::ifstream in(err);
    std::stringstream s;
    s << in.rdbuf();
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, s.str()};
}

struct Exr {
    std::vector<float> rgba;
    std::string space;
};

Exr read_exr(const fs::path& path) {
    auto in = OIIO::ImageInput::open(path.string());
    REQUIRE(in);
    const OIIO::ImageSpec& spec = in->spec();
    REQUIRE(spec.nchannels == 4);
    Exr e;
    e.rgba.resize(std::size_t(spec.width) * std::size_t(spec.height) * 4);
    REQUIRE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, e.rgba.data()));
    e.space = spec.get_string_attribute("pyre:colour_space");
    return e;
}

// The largest difference of the colour channels relative to the image's peak.
double max_relative_difference(const Exr& a, const Exr& b) {
    REQUIRE(a.rgba.size() == b.rgba.size());
    double peak = 0.0, worst = 0.0;
    for (std::size_t n = 0; n < a.rgba.size(); ++n)
        if (n % 4 != 3) peak = std::max(peak, double(std::fabs(a.rgba[n])));
    REQUIRE(peak > 0.0);
    for (std::size_t n = 0; n < a.rgba.size(); ++n)
        if (n % 4 != 3) worst = std::max(worst, double(std::fabs(a.rgba[n] - b.rgba[n])) / peak);
    return worst;
}

}  // namespace

TEST_CASE("between pyre's config and Blender's the interchange route gives the primaries' matrices", "[colour][ocio]") {
    const ColourPipeline theirs = blender();
    const ColourPipeline ours = ColourPipeline::embedded_default();
    // Both Rec.709 primaries and D65: the identity, to the ACES round trip's precision.
    const pyre::Matrix3 same = theirs.matrix_from_config(ours, "Linear Rec.709 (sRGB)", "Linear");
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) CHECK(same(r, c) == Approx(r == c ? 1.0 : 0.0).margin(1e-3));
    // ACEScg (AP1, white D60) to Rec.709 (D65): the published AP1 -> Rec.709 matrix
    // (Bradford), e.g. the ACES reference, rows 1.7051 -0.6218 -0.0833 / -0.1302 1.1408
    // -0.0106 / -0.0240 -0.1290 1.1530.
    const pyre::Matrix3 ap1 = theirs.matrix_from_config(ours, "ACEScg", "Linear");
    const double expected[9] = {1.7051, -0.6218, -0.0833, -0.1302, 1.1408, -0.0106, -0.0240, -0.1290, 1.1530};
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) CHECK(ap1(r, c) == Approx(expected[3 * r + c]).margin(2e-3));
    CHECK(ours.interchange_roles_of("ACES2065-1") == "aces_interchange");
    CHECK(ours.interchange_roles_of("Linear Rec.709 (sRGB)").empty());
    CHECK(theirs.role_colour_space("aces_interchange") == "Linear ACES");
}

TEST_CASE("a frame baked with pyre's config renders under Blender's config in the same colours", "[colour][ocio][cli]") {
    blender();
    const fs::path dir = pyre::test::scratch_dir("colour_configs");
    REQUIRE(run_pyre(dir, "-q bake builtin:fire -o fire.vdb").code == 0);
    const auto render_of = [](const std::string& input) { return "-q render " + input + " --width 48 --height 72 -o "; };
    const std::string render = render_of("fire.vdb");
    REQUIRE(run_pyre(dir, render + "ours.exr").code == 0);
    const Run theirs = run_pyre(dir, render + "theirs.exr", blender_config);
    INFO(theirs.err);
    REQUIRE(theirs.code == 0);
    const Exr a = read_exr(dir / "ours.exr"), b = read_exr(dir / "theirs.exr");
    CHECK(a.space == "Linear Rec.709 (sRGB)");
    CHECK(b.space == "Linear");  // Blender's scene_linear
    CHECK(max_relative_difference(a, b) < 1e-3);
    // A PNG through Blender's display (its Filmic view): no "unknown colour space".
    CHECK(run_pyre(dir, render + "theirs.png", blender_config).code == 0);

    // ACES2065-1 emission from a config that is no longer there: the interchange role it
    // recorded finds Blender's 'Linear ACES'.
    const fs::path copy = dir / "config-copy.ocio";
    {
        std::ofstream out(copy);
        out << pyre::embedded::default_ocio_config;
    }
    REQUIRE(run_pyre(dir, "-q bake builtin:fire -o aces.vdb --colorspace ACES2065-1 --ocio '" + copy.string() + "'").code == 0);
    REQUIRE(run_pyre(dir, render_of("aces.vdb") + "aces_ours.exr --ocio '" + copy.string() + "'").code == 0);
    fs::remove(copy);
    const Run by_role = run_pyre(dir, render_of("aces.vdb") + "aces_theirs.exr", blender_config);
    INFO(by_role.err);
    REQUIRE(by_role.code == 0);
    const Exr c = read_exr(dir / "aces_ours.exr"), d = read_exr(dir / "aces_theirs.exr");
    CHECK(d.space == "Linear ACES");
    CHECK(max_relative_difference(c, d) < 1e-6);  // the same numbers, named by the role

    // A config named by a relative path: the file records where it is, so a render from
    // another working directory still finds it and converts.
    {
        std::ofstream out(dir / "relative.ocio");
        out << pyre::embedded::default_ocio_config;
    }
    REQUIRE(run_pyre(dir, "-q bake builtin:fire -o acescg.vdb --colorspace ACEScg --ocio relative.ocio").code == 0);
    fs::create_directories(dir / "elsewhere");
    const Run elsewhere = run_pyre(dir / "elsewhere", render_of("../acescg.vdb") + "acescg.exr", blender_config);
    INFO(elsewhere.err);
    CHECK(elsewhere.code == 0);
    CHECK(read_exr(dir / "elsewhere/acescg.exr").space == "Linear");
    CHECK(max_relative_difference(a, read_exr(dir / "elsewhere/acescg.exr")) < 1e-3);

    // Linear Rec.709 from that vanished config has no interchange role: refused, naming
    // the file, both configs and --source-space; with it, rendered as told.
    const fs::path copy2 = dir / "config-copy2.ocio";
    {
        std::ofstream out(copy2);
        out << pyre::embedded::default_ocio_config;
    }
    REQUIRE(run_pyre(dir, "-q bake builtin:fire -o rec709.vdb --ocio '" + copy2.string() + "'").code == 0);
    fs::remove(copy2);
    const Run refused = run_pyre(dir, render_of("rec709.vdb") + "refused.exr", blender_config);
    CHECK(refused.code == 2);
    CHECK_THAT(refused.err, Catch::Contains("rec709.vdb") && Catch::Contains("'Linear Rec.709 (sRGB)'") &&
                                Catch::Contains("cannot be read here") && Catch::Contains("--source-space") &&
                                Catch::Contains("'Linear ACES'"));
    CHECK(!fs::exists(dir / "refused.exr"));
    const Run told = run_pyre(dir, render_of("rec709.vdb") + "told.exr --source-space Linear", blender_config);
    INFO(told.err);
    REQUIRE(told.code == 0);
    CHECK(max_relative_difference(a, read_exr(dir / "told.exr")) < 1e-6);
    // --source-space must be an emission space of the config.
    const Run data = run_pyre(dir, render_of("rec709.vdb") + "data.exr --source-space Non-Color", blender_config);
    CHECK(data.code == 2);
    CHECK_THAT(data.err, Catch::Contains("--source-space"));
}
