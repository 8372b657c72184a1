// Scene files: every key reaches its Scene field in SI units, the shipped scenes
// parse to the setups they document, and bad files fail naming file, line, key and
// allowed range.
#include "pyre/core/error.hpp"
#include "scene/scene_file.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

using namespace pyre::sim;
using Catch::Contains;

namespace {
const std::string kScenes = std::string(PYRE_SOURCE_DIR) + "/scenes/";

// A minimal valid scene (one source) with `extra` appended.
std::string minimal(const std::string& extra = "") {
    return "[domain]\ncells = [8, 16, 8]\ncell_size_m = 0.125\n"
           "[[source]]\nshape = \"sphere\"\ncentre_m = [0.5, 0.25, 0.5]\nradius_m = 0.2\n" +
           extra;
}

pyre::ErrorKind kind_of(const std::string& text) {
    try {
        parse_scene(text, "t.toml");
    } catch (const pyre::Error& e) {
        return e.kind();
    }
    FAIL("scene parsed although it should not");
    return pyre::ErrorKind::Numerical;
}
}  // namespace

TEST_CASE("the embedded default scene is scenes/default.toml", "[scene]") {
    std::ifstream in(kScenes + "default.toml");
    const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    CHECK(file == std::string(default_scene_text()));
    const Scene s = default_scene();
    CHECK(s.name == "default");
    REQUIRE(s.sources.size() == 1);
    CHECK(s.sources[0].shape == SourceShape::Disc);
    CHECK(s.emission_bands == 8);
    CHECK(s.frame_count() == 48);
}

TEST_CASE("the report's figure setups have its resolutions and flame speeds", "[scene]") {
    const Scene a = load_scene_file(kScenes + "nguyen02_fig_s0.1.toml");
    CHECK(a.cells == std::array<int, 3>{30, 60, 30});
    CHECK(a.scalar_upres == 4);  // 120 x 240 x 120 temperature
    CHECK(a.cells[1] * a.scalar_upres == 240);
    CHECK(a.flame_speed_m_per_s == 0.1);
    const Scene b = load_scene_file(kScenes + "nguyen02_fig_s0.2.toml");
    CHECK(b.cells == std::array<int, 3>{60, 120, 60});
    CHECK(b.flame_speed_m_per_s == 0.2);
    // Both span the same 1 x 2 x 1 m box.
    for (int axis = 0; axis < 3; ++axis)
        CHECK(a.cells[axis] * a.cell_size_m == Approx(b.cells[axis] * b.cell_size_m).epsilon(1e-12));
}

TEST_CASE("every key lands in its field, in SI units", "[scene]") {
    const Scene s = parse_scene(R"(name = "unit check"
[domain]
origin_m = [-1, 0, 2.5]
cells = [10, 20, 12]
cell_size_m = 0.05
scalar_upres = 3
[[source]]
shape = "box"
centre_m = [-0.5, 0.1, 2.8]
half_size_m = [0.1, 0.05, 0.2]
direction = [0, 0, 2]
speed_m_per_s = 2.5
[[source]]
shape = "disc"
centre_m = [-0.6, 0.2, 2.9]
radius_m = 0.07
direction = [0.6, 0.8, 0]
[combustion]
flame_speed_m_per_s = 0.25
rho_fuel_kg_per_m3 = 1.2
rho_hot_kg_per_m3 = 0.3
soot_yield_per_s = 0.5
soot_decay_per_s = 0.1
soot_inception_time_s = 0.04
eddy_diffusivity_m2_per_s = 0.003
low_oxygen_smoke = true
[temperature]
T_air_K = 290
T_ignition_K = 900
T_max_K = 1800
rise_time_s = 0.03
cooling_c_T_K_per_s = 2500
[forces]
buoyancy_alpha_m_per_s2_per_K = 0.004
vorticity_eps_fuel = 0.25
vorticity_eps_hot = 1.5
[medium]
sigma_a_soot_per_m = 15
sigma_a_hot_gas_per_m = 3
[time]
duration_s = 0.5
fps = 30
cfl = 0.8
pressure_tolerance = 1e-5
[output]
emission_bands = 4
adapt_white_K = 3000
checkpoint_every_frames = 5
)", "units.toml");
    CHECK(s.name == "unit check");
    CHECK(s.origin_m == Vec3d{-1.0, 0.0, 2.5});
    CHECK(s.cells == std::array<int, 3>{10, 20, 12});
    CHECK(s.cell_size_m == 0.05);
    CHECK(s.scalar_upres == 3);
    REQUIRE(s.sources.size() == 2);
    CHECK(s.sources[0].shape == SourceShape::Box);
    CHECK(s.sources[0].half_size_m == Vec3d{0.1, 0.05, 0.2});
    CHECK(s.sources[0].direction == Vec3d{0.0, 0.0, 1.0});  // normalised
    CHECK(s.sources[0].speed_m_per_s == 2.5);
    CHECK(s.sources[1].shape == SourceShape::Disc);
    CHECK(s.sources[1].radius_m == 0.07);
    CHECK(s.sources[1].direction == Vec3d{0.6, 0.8, 0.0});  // already unit: kept exactly
    CHECK(s.sources[1].speed_m_per_s == FuelSource{}.speed_m_per_s);  // default
    CHECK(s.flame_speed_m_per_s == 0.25);
    CHECK(s.rho_fuel_kg_per_m3 == 1.2);
    CHECK(s.rho_hot_kg_per_m3 == 0.3);
    CHECK(s.soot_yield_per_s == 0.5);
    CHECK(s.soot_decay_per_s == 0.1);
    CHECK(s.soot_inception_time_s == 0.04);
    CHECK(s.eddy_diffusivity_m2_per_s == 0.003);
    CHECK(s.low_oxygen_smoke);
    CHECK(s.T_air_K == 290.0);
    CHECK(s.T_ignition_K == 900.0);
    CHECK(s.T_max_K == 1800.0);
    CHECK(s.temperature_curve.rise_time_s == 0.03);
    CHECK(s.cooling_c_T_per_s == 2500.0);
    CHECK(s.buoyancy_alpha_m_per_s2_K == 0.004);
    CHECK(s.vorticity_eps_fuel == 0.25);
    CHECK(s.vorticity_eps_hot == 1.5);
    CHECK(s.sigma_a_soot_per_m == 15.0);
    CHECK(s.sigma_a_hot_gas_per_m == 3.0);
    CHECK(s.duration_s == 0.5);
    CHECK(s.fps == 30.0);
    CHECK(s.frame_count() == 15);
    CHECK(s.cfl == 0.8);
    CHECK(s.pressure_tolerance == 1e-5);
    CHECK(s.emission_bands == 4);
    CHECK(s.adapt_white_K == 3000.0);
    CHECK(s.checkpoint_every_frames == 5);

    // Written back and read again, the scene is bitwise the same.
    const std::string text = scene_to_toml(s);
    const Scene again = parse_scene(text, "again.toml");
    CHECK(scene_to_toml(again) == text);
    CHECK(again.cell_size_m == s.cell_size_m);
    CHECK(again.sources[1].direction == s.sources[1].direction);
    const Scene d = default_scene();
    CHECK(scene_to_toml(parse_scene(scene_to_toml(d), "d.toml")) == scene_to_toml(d));
}

TEST_CASE("a negative zero in a vector is written back as a float and keeps its sign", "[scene]") {
    // A fuzz finding: [0.0, 0.0, -0.0] was written as [0, 0, -0], the integer -0, which
    // reads back as +0.
    const Scene s = parse_scene("[domain]\norigin_m = [0.0, 0.0, -0.0]\n", "z.toml");
    REQUIRE(std::signbit(s.origin_m[2]));
    const std::string text = scene_to_toml(s);
    CHECK(text.find("origin_m = [0.0, 0.0, -0.0]") != std::string::npos);
    const Scene again = parse_scene(text, "again.toml");
    CHECK(std::signbit(again.origin_m[2]));
    CHECK(scene_to_toml(again) == text);
}

TEST_CASE("keys nested deeper than any scene are refused before parsing, naming the line", "[scene]") {
    // 50,000 segments of a dotted key (or table header) overflowed the stack inside the
    // TOML parser: a segfault, where 20,000 still parsed.
    std::string dotted = "name = \"deep\"\n";
    for (int i = 0; i < 50000; ++i) dotted += "a.";
    const std::string header = "[" + dotted.substr(dotted.find('\n') + 1) + "a]\n";
    dotted += "a = 1\n";
    for (const std::string& text : {dotted, header})
        CHECK_THROWS_WITH(parse_scene(text, "deep.toml"),
                          Contains(":2: not a valid scene file: more than 1000 dots on one line") ||
                              Contains("deep.toml:1: not a valid scene file: more than 1000 dots"));
    // A name is bounded (it travels in every frame's metadata); a 50 MB one used to run.
    CHECK_THROWS_WITH(parse_scene("name = \"" + std::string(1025, 'n') + "\"\n", "long.toml"),
                      Contains("long.toml:1:8: scene key 'name' is 1025 bytes long: allowed at most 1024"));
    // Dots inside strings and comments do not count.
    std::string quoted = "name = \"" + std::string(1000, '.') + "\" # " + std::string(5000, '.') + "\n";
    quoted += "[domain] # " + std::string(5000, '.') + "\norigin_m = [0.0, 0.0, 0.0] # '" + std::string(5000, '.') + "\n";
    CHECK(parse_scene(quoted, "dots.toml").name == std::string(1000, '.'));
}

TEST_CASE("a name with quotes, backslashes and control characters is written back escaped", "[scene]") {
    const Scene s = parse_scene("name = \"a\\\"b\\\\c\\nd\\te\\u0001f\\u007F\"\n", "n.toml");
    REQUIRE(s.name == std::string("a\"b\\c\nd\te\x01" "f\x7f"));
    const std::string text = scene_to_toml(s);
    CHECK(text.rfind("name = \"a\\\"b\\\\c\\u000Ad\te\\u0001f\\u007F\"\n", 0) == 0);
    CHECK(parse_scene(text, "again.toml").name == s.name);
}

TEST_CASE("keys left out take the default scene's values", "[scene]") {
    const Scene s = parse_scene(minimal(), "t.toml");
    const Scene d = default_scene();
    CHECK(s.flame_speed_m_per_s == d.flame_speed_m_per_s);
    CHECK(s.buoyancy_alpha_m_per_s2_K == d.buoyancy_alpha_m_per_s2_K);
    CHECK(s.T_max_K == d.T_max_K);
    CHECK(s.fps == d.fps);
    CHECK(s.scalar_upres == d.scalar_upres);
    CHECK(s.emission_bands == d.emission_bands);
    // The given source replaces the default burner; its own missing keys take the
    // FuelSource defaults.
    REQUIRE(s.sources.size() == 1);
    CHECK(s.sources[0].shape == SourceShape::Sphere);
    CHECK(s.sources[0].direction == Vec3d{0.0, 1.0, 0.0});
    // No [[source]] at all: the default burner.
    const Scene t = parse_scene("[time]\nfps = 30\n", "t.toml");
    REQUIRE(t.sources.size() == 1);
    CHECK(t.sources[0].shape == d.sources[0].shape);
    CHECK(t.sources[0].radius_m == d.sources[0].radius_m);
    CHECK(t.fps == 30.0);
}

TEST_CASE("unknown keys are errors naming file, line and the allowed keys", "[scene][errors]") {
    CHECK_THROWS_WITH(parse_scene(minimal("[combustion]\nflame_sped_m_per_s = 0.2\n"), "t.toml"),
                      Contains("t.toml:9:1") && Contains("unknown scene key 'combustion.flame_sped_m_per_s'") &&
                          Contains("flame_speed_m_per_s"));
    CHECK_THROWS_WITH(parse_scene(minimal("[solver]\nx = 1\n"), "t.toml"),
                      Contains("t.toml:8:") && Contains("unknown scene key 'solver'") && Contains("domain"));
    CHECK_THROWS_WITH(parse_scene(minimal("colour = 3\n"), "t.toml"),
                      Contains("unknown scene key 'source[0].colour'"));
    CHECK(kind_of(minimal("[time]\nframes = 3\n")) == pyre::ErrorKind::InvalidArgument);
}

TEST_CASE("out-of-range values name the key and the allowed range", "[scene][errors]") {
    CHECK_THROWS_WITH(parse_scene(minimal("[time]\nfps = 0\n"), "t.toml"),
                      Contains("t.toml:9:7") && Contains("'time.fps' = 0 is out of range") &&
                          Contains("allowed (0, 1000] frames per second"));
    CHECK_THROWS_WITH(parse_scene(minimal("[combustion]\nflame_speed_m_per_s = -0.1\n"), "t.toml"),
                      Contains("'combustion.flame_speed_m_per_s' = -0.1") && Contains("[0, 10] m/s"));
    CHECK_THROWS_WITH(parse_scene("[domain]\ncells = [8, 2, 8]\n", "t.toml"),
                      Contains("t.toml:2:") && Contains("'domain.cells[1]' = 2") && Contains("[4, 2048] cells"));
    CHECK_THROWS_WITH(parse_scene(minimal("[domain]\n"), "t.toml"), Contains("domain"));  // redefined table
    CHECK_THROWS_WITH(parse_scene(minimal("[output]\nemission_bands = 100\n"), "t.toml"),
                      Contains("'output.emission_bands' = 100") && Contains("[0, 64]"));
    CHECK_THROWS_WITH(parse_scene(minimal("[time]\ncfl = \"big\"\n"), "t.toml"),
                      Contains("'time.cfl' must be a number, got a string"));
    CHECK_THROWS_WITH(parse_scene(minimal("[temperature]\nT_max_K = 800\n"), "t.toml"),
                      Contains("'temperature.T_max_K' = 800 must exceed temperature.T_ignition_K = 1000"));
    CHECK_THROWS_WITH(parse_scene(minimal("[combustion]\nrho_hot_kg_per_m3 = 2\n"), "t.toml"),
                      Contains("'combustion.rho_hot_kg_per_m3' = 2 must not exceed"));
    CHECK_THROWS_WITH(parse_scene(minimal("[output]\nadapt_white_K = 500\n"), "t.toml"),
                      Contains("'output.adapt_white_K' = 500") && Contains("[1000, 25000] kelvin"));
    CHECK(kind_of(minimal("[time]\nduration_s = -1\n")) == pyre::ErrorKind::InvalidArgument);
    CHECK_THROWS_WITH(parse_scene(minimal("[time]\nvelocity_advection = \"bfecc\"\n"), "t.toml"),
                      Contains("t.toml:9:") && Contains("'time.velocity_advection' = \"bfecc\"") &&
                          Contains("\"semi-lagrangian\", \"maccormack\""));
    CHECK(parse_scene(minimal("[time]\nvelocity_advection = \"maccormack\"\n"), "t.toml").velocity_advection ==
          VelocityAdvection::MacCormack);
    CHECK(parse_scene(minimal(""), "t.toml").velocity_advection == VelocityAdvection::SemiLagrangian);
}

TEST_CASE("sources are checked against their shape and the domain", "[scene][errors]") {
    const std::string domain = "[domain]\ncells = [8, 16, 8]\ncell_size_m = 0.125\n";
    CHECK_THROWS_WITH(parse_scene(domain + "[[source]]\nshape = \"cone\"\n", "t.toml"),
                      Contains("t.toml:5:") && Contains("'source[0].shape' = \"cone\"") && Contains("\"disc\""));
    CHECK_THROWS_WITH(parse_scene(domain + "[[source]]\nshape = \"box\"\ncentre_m = [0.5, 0.5, 0.5]\nradius_m = 1\n",
                                  "t.toml"),
                      Contains("'source[0].radius_m' does not apply to a box source"));
    CHECK_THROWS_WITH(parse_scene(domain + "[[source]]\ncentre_m = [0.5, 2.5, 0.5]\n", "t.toml"),
                      Contains("t.toml:5:") && Contains("'source[0].centre_m'") && Contains("outside the domain"));
    CHECK_THROWS_WITH(parse_scene(domain + "[[source]]\ncentre_m = [0.5, 0.5, 0.5]\ndirection = [0, 0, 0]\n",
                                  "t.toml"),
                      Contains("'source[0].direction' must not be the zero vector"));
    CHECK_THROWS_WITH(parse_scene("source = []\n" + domain, "t.toml"),
                      Contains("t.toml") && Contains("'source' is empty"));
    // The default burner (at x = z = 0.5 m) lies outside a smaller domain: named.
    CHECK_THROWS_WITH(parse_scene("[domain]\ncells = [4, 16, 4]\ncell_size_m = 0.0625\n", "t.toml"),
                      Contains("source[0].centre_m") && Contains("outside the domain"));
}

TEST_CASE("missing files and TOML syntax errors are input-file errors", "[scene][errors]") {
    const std::string missing = (std::filesystem::temp_directory_path() / "pyre_no_such_scene.toml").string();
    CHECK_THROWS_WITH(load_scene_file(missing), Contains(missing) && Contains("cannot open scene file"));
    CHECK(kind_of("[domain\ncells = 3\n") == pyre::ErrorKind::InputFile);
    CHECK_THROWS_WITH(parse_scene("name = \"x\"\ncells = [1, 2\n", "bad.toml"),
                      Contains("bad.toml:") && Contains("not a valid scene file (TOML)"));
}
