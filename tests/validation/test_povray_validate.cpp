// pyre's marcher against POV-Ray on the same volume and camera, and the
// `pyre export povray` / `pyre validate povray` commands end to end.
#include "validation/povray/synthetic_volume.hpp"
#include "validation/povray/validation.hpp"
#include "support/external_tool.hpp"
#include "support/povray_test_util.hpp"
#include "pyre/medium/grid_medium.hpp"

#include <catch2/catch.hpp>

using namespace pyre;
using namespace pyre::povray;

TEST_CASE("pyre matches POV-Ray on a smooth 48^3 fire at 128x128, error falling with the step",
          "[povray][validate]") {
    pyre::test::require_tool("povray", "povray");
    SyntheticSpec spec;
    spec.kind = SyntheticKind::SmoothFire;
    spec.size = 48;
    const GridMedium medium = medium_from_openvdb(make_synthetic_volume(spec), MediumOptions{});
    // Not axis-aligned: from above and to the side, tilted up vector.
    const Camera camera(Vec3(1.1, 1.25, 1.6), Vec3(0.0, 0.48, 0.0), Vec3(0.1, 1.0, 0.05), 42.0, 128, 128);
    ValidationOptions options;
    options.output_dir = test_util::scratch_dir("validate_smooth").string();
    options.source = "smooth-fire";
    options.step_voxels = 0.5;
    const ValidationReport r = validate_against_povray(medium, camera, options);

    // The validation's bar: within 0.5 % mean relative error at a step of ½ voxel or finer.
    constexpr double kMeanTolerance = 0.005;
    CHECK(r.judged.metrics.lit_pixels > 2000);
    CHECK(r.judged.metrics.mean_relative < kMeanTolerance);
    CHECK(r.passed);
    REQUIRE(r.sweep.size() == 4);
    for (std::size_t i = 0; i < r.sweep.size(); ++i) {
        INFO("step " << r.sweep[i].step_voxels << ": mean " << 100 * r.sweep[i].metrics.mean_relative << " %");
        if (r.sweep[i].step_voxels <= 0.5) CHECK(r.sweep[i].metrics.mean_relative < kMeanTolerance);
        if (i > 0) CHECK(r.sweep[i].metrics.mean_relative < r.sweep[i - 1].metrics.mean_relative);
    }
    CHECK(test_util::exists(r.pyre_image));
    CHECK(test_util::exists(r.povray_image));
    CHECK(test_util::exists(r.error_image));
    CHECK(test_util::exists(r.plot_image));
}

namespace {
const std::string pyre_bin = PYRE_BINARY;

// A 16³ smooth fire written by `pyre validate scene`.
std::string small_scene(const test_util::fs::path& dir) {
    const std::string vdb = (dir / "fire.vdb").string();
    REQUIRE(test_util::run_shell(pyre_bin + " -q validate scene smooth-fire --size 16 -o " + vdb) == 0);
    return vdb;
}
}  // namespace

TEST_CASE("pyre export povray writes df3 fields, the scene and a script that renders it", "[povray][cli]") {
    pyre::test::require_tool("povray", "povray");
    const auto dir = test_util::scratch_dir("cli_export");
    const std::string vdb = small_scene(dir);
    const auto out = dir / "pov";
    REQUIRE(test_util::run_shell(pyre_bin + " -q export povray " + vdb + " -o " + out.string() +
                                 " --width 40 --height 24 --eye 1,1,2 --fov 35") == 0);
    for (const char* f : {"scene.pov", "run.sh", "emission_r.df3", "emission_g.df3", "emission_b.df3", "sigma_a.df3"})
        CHECK(test_util::exists(out / f));
    const std::string pov = test_util::read_text(out / "scene.pov");
    CHECK_THAT(pov, Catch::Contains("+W40 +H24"));
    CHECK_THAT(pov, Catch::Contains("location <1, 1, 2>"));
    CHECK_THAT(pov, Catch::Contains("angle 35"));
    CHECK(test_util::run_shell((out / "run.sh").string() + " >/dev/null 2>&1") == 0);
    CHECK(test_util::exists(out / "povray.exr"));
}

TEST_CASE("pyre validate povray: exit 7 above tolerance, clear errors without or with a failing povray",
          "[povray][cli]") {
    pyre::test::require_tool("povray", "povray");
    const auto dir = test_util::scratch_dir("cli_validate");
    const std::string vdb = small_scene(dir);
    const std::string base = pyre_bin + " -q validate povray " + vdb + " --width 32 --height 32 --sweep-voxels 1 -o ";
    CHECK(test_util::run_shell(base + (dir / "ok").string() + " --tolerance 5") == 0);
    CHECK(test_util::exists(dir / "ok" / "error_vs_step.png"));
    CHECK(test_util::run_shell(base + (dir / "tight").string() + " --tolerance 0") == 7);

    // No povray on PATH: exit 6 and the install command.
    const std::string log = (dir / "stderr.txt").string();
    CHECK(test_util::run_shell("env -u PYRE_POVRAY PATH=/nonexistent " + base + (dir / "missing").string() + " 2>" +
                               log) == 6);
    CHECK_THAT(test_util::read_text(log), Catch::Contains("apt-get install povray"));

    // A povray that fails: its message is shown.
    const auto fake = dir / "fake_povray";
    {
        std::ofstream(fake) << "#!/bin/sh\necho 'File: scene.pov  Line: 3' >&2\necho 'Parse Error: boom' >&2\nexit 1\n";
    }
    test_util::fs::permissions(fake, test_util::fs::perms::owner_all);
    CHECK(test_util::run_shell("PYRE_POVRAY=" + fake.string() + " " + base + (dir / "fails").string() + " 2>" + log) ==
          6);
    CHECK_THAT(test_util::read_text(log), Catch::Contains("Parse Error: boom") && Catch::Contains("exit code 1"));
}
