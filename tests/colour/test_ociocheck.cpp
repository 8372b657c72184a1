// OpenColorIO's own checker on the shipped config: valid, no warnings, and the
// tone-mapping view present.
#include "support/external_tool.hpp"
#include "support/scratch_dir.hpp"

#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

TEST_CASE("ociocheck passes on ocio/config.ocio, without warnings or errors", "[colour][ocio][external]") {
    const std::string config = std::string(PYRE_SOURCE_DIR) + "/ocio/config.ocio";
    pyre::test::require_tool("ociocheck", "opencolorio-tools");
    const std::string log = (pyre::test::scratch_dir("ociocheck") / "ociocheck.txt").string();
    const int status = std::system(("ociocheck --iconfig '" + config + "' >" + log + " 2>&1").c_str());
    std::ifstream in(log);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string out = ss.str();
    INFO(out);
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 0);
    CHECK(out.find("Validation **\npassed") != std::string::npos);
    for (const char* bad : {"WARNING", "Warning", "ERROR", "error"})
        CHECK(out.find(bad) == std::string::npos);
    CHECK(out.find("sRGB - Tone mapped") != std::string::npos);
    std::remove(log.c_str());
}
