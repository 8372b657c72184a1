// `pyre validate povray` over a frame pattern, as a farm task: one directory a frame
// with its report written last, chunks, complete reports skipped, and a failure above
// tolerance still counted when its report is skipped.
#include "support/external_tool.hpp"
#include "support/povray_test_util.hpp"

#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

using namespace pyre;
namespace fs = std::filesystem;

TEST_CASE("validate povray takes a chunk of a frame pattern and skips frames already reported", "[povray][farm]") {
    pyre::test::require_tool("povray", "povray");
    const fs::path dir = test_util::scratch_dir("validate_farm");
    const std::string pyre = "cd '" + dir.string() + "' && '" + PYRE_BINARY + "' -q --threads 2 ";
    for (int f = 1; f <= 3; ++f)
        REQUIRE(test_util::run_shell(pyre + "validate scene smooth-fire --size 16 -o v.000" + std::to_string(f) +
                                     ".vdb") == 0);
    const std::string validate =
        pyre + "validate povray 'v.####.vdb' --frames 1-3 -o val --width 48 --height 48 --sweep-voxels 0.5 ";
    REQUIRE(test_util::run_shell(validate + "--chunk 2 --task-index 1 >/dev/null 2>&1") == 0);
    CHECK(!test_util::exists(dir / "val/0001"));
    REQUIRE(test_util::exists(dir / "val/0003/report.txt"));
    const std::string report = test_util::read_text(dir / "val/0003/report.txt");
    CHECK_THAT(report, Catch::Contains("result PASS") && Catch::Contains("pyre:output_key ") &&
                           Catch::Contains("source v.0003.vdb"));
    // The whole range: frame 3 skipped, 1 and 2 made.
    const auto before = fs::last_write_time(dir / "val/0003/report.txt");
    const std::string err = (dir / "err.txt").string();
    REQUIRE(test_util::run_shell(validate + ">/dev/null 2>'" + err + "'") == 0);
    CHECK(fs::last_write_time(dir / "val/0003/report.txt") == before);
    CHECK(test_util::exists(dir / "val/0001/report.txt"));
    // Quiet: POV-Ray's own output goes to each frame's log (-o relative to the working
    // directory), nothing to the task's stderr.
    CHECK(test_util::read_text(err).empty());
    CHECK_THAT(test_util::read_text(dir / "val/0001/povray/povray.log"), Catch::Contains("POV-Ray finished"));
    // --pending: the frames whose reports are missing.
    fs::remove(dir / "val/0002/report.txt");
    const std::string out = (dir / "out.txt").string();
    CHECK(test_util::run_shell(validate + "--pending >'" + out + "' 2>/dev/null") == 0);
    CHECK(test_util::read_text(out) == "2\n");
    REQUIRE(test_util::run_shell(validate + ">/dev/null 2>/dev/null") == 0);
    // Above a tolerance no frame meets: exit 7 naming the frames, and again when the
    // reports are skipped.
    const std::string strict = validate + "--tolerance 0.0001 ";
    CHECK(test_util::run_shell(strict + ">/dev/null 2>'" + err + "'") == 7);
    CHECK_THAT(test_util::read_text(err), Catch::Contains("3 of 3 frame(s) above tolerance: 1-3"));
    const auto failed = fs::last_write_time(dir / "val/0002/report.txt");
    CHECK(test_util::run_shell(strict + "--chunk 2 --task-index 0 >/dev/null 2>'" + err + "'") == 7);
    CHECK_THAT(test_util::read_text(err), Catch::Contains("2 of 2 frame(s) above tolerance: 1-2"));
    CHECK(fs::last_write_time(dir / "val/0002/report.txt") == failed);
}
