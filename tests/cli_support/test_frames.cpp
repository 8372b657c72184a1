#include "cli_support/frames.hpp"
#include "pyre/core/error.hpp"

#include <catch2/catch.hpp>

using namespace pyre::cli;

TEST_CASE("frame patterns expand with zero padding", "[frames]") {
    CHECK(expand_frame("fire.####.vdb", 7) == "fire.0007.vdb");
    CHECK(expand_frame("out/fire.%04d.vdb", 123) == "out/fire.0123.vdb");
    CHECK(expand_frame("f%d.vdb", 42) == "f42.vdb");
    CHECK_THROWS_AS(expand_frame("fire.vdb", 1), pyre::Error);
}

TEST_CASE("frame ranges parse and reject nonsense", "[frames]") {
    const FrameRange r = parse_frame_range("3-10");
    CHECK(r.first == 3);
    CHECK(r.last == 10);
    CHECK(parse_frame_range("5").last == 5);
    CHECK_THROWS_AS(parse_frame_range("10-3"), pyre::Error);
    CHECK_THROWS_AS(parse_frame_range("a-b"), pyre::Error);
}

TEST_CASE("frame plans pair inputs with outputs", "[frames]") {
    const auto plan = plan_frames("in.####.vdb", "out.%04d.vdb", "1-3");
    REQUIRE(plan.size() == 3);
    CHECK(plan[2].input == "in.0003.vdb");
    CHECK(plan[2].output == "out.0003.vdb");
    CHECK(plan_frames("a.vdb", "b.vdb", "").size() == 1);
    CHECK_THROWS_AS(plan_frames("in.####.vdb", "out.vdb", "1-3"), pyre::Error);
    CHECK_THROWS_AS(plan_frames("in.####.vdb", "out.####.vdb", ""), pyre::Error);
}
