// Farm-safe bake and render: a range split into chunks, run task by task in any order,
// gives the frames of one run over the whole range bit for bit; complete current frames
// are skipped, stale ones redone; a failed frame is named and the others still made.
#include "support/farm_fixtures.hpp"
#include "support/scratch_dir.hpp"

#include <catch2/catch.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

namespace fs = std::filesystem;

namespace {

struct Run {
    int code;
    std::string err;
};

// `pyre --threads 2 ARGS` in `dir` (no -q unless ARGS has it), stderr kept.
Run run_pyre(const fs::path& dir, const std::string& args, const std::string& env = "") {
    const fs::path err = dir / "err.txt";
    const std::string cmd = "cd '" + dir.string() + "' && env -u OCIO -u SLURM_ARRAY_TASK_ID -u SLURM_ARRAY_TASK_MIN " +
                            env + " '" + PYRE_BINARY + "' --threads 2 " + args + " 2>'" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    std::ifstream in(err);
    std::stringstream s;
    s << in.rdbuf();
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, s.str()};
}

std::string read_text(const fs::path& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

// The same, with stdout kept too.
struct Printed {
    int code;
    std::string out, err;
};
Printed run_pyre_printed(const fs::path& dir, const std::string& args) {
    const fs::path out = dir / "out.txt";
    const Run r = run_pyre(dir, args + " >'" + out.string() + "'");
    std::ifstream in(out);
    std::stringstream s;
    s << in.rdbuf();
    return {r.code, s.str(), r.err};
}

// Eight frames of the embedded default scene in DIR/sim.
fs::path simulated(const std::string& name) {
    const fs::path dir = pyre::test::scratch_dir("farm_cli_" + name);
    const Run sim = run_pyre(dir, "-q simulate -o sim --frames 8");
    INFO(sim.err);
    REQUIRE(sim.code == 0);
    return dir;
}

// DIR/fire.NNNN.EXT
std::string frame(const std::string& dir, int f, const std::string& ext) {
    char number[16];
    std::snprintf(number, sizeof number, "%04d", f);
    return dir + "/fire." + number + "." + ext;
}

const std::string bake_args = "bake 'sim/fire.####.vdb' --frames 1-8";
const std::string render_args = "render --frames 1-8 --width 48 --height 72";

fs::file_time_type mtime(const fs::path& p) { return fs::last_write_time(p); }

}  // namespace

TEST_CASE("farm tasks in any order make one machine's frames bit for bit: auto adaptation and exposure", "[cli][farm]") {
    const fs::path dir = simulated("equal");
    fs::create_directories(dir / "one");
    fs::create_directories(dir / "farm");
    REQUIRE(run_pyre(dir, "-q " + bake_args + " -o 'one/fire.####.vdb'").code == 0);
    REQUIRE(run_pyre(dir, "-q " + render_args + " 'one/fire.####.vdb' -o 'one/fire.####.png'").code == 0);
    // Chunks of 3: tasks 0-2 take 1-3, 4-6, 7-8; run last first.
    for (int task : {2, 0, 1}) {
        const std::string chunk = " --chunk 3 --task-index " + std::to_string(task);
        const Run bake = run_pyre(dir, "-q " + bake_args + " -o 'farm/fire.####.vdb'" + chunk);
        INFO(bake.err);
        REQUIRE(bake.code == 0);
    }
    // The index from Slurm's array variables (an array numbered from 1).
    for (int id : {3, 1, 2}) {
        const Run render = run_pyre(dir, "-q " + render_args + " 'farm/fire.####.vdb' -o 'farm/fire.####.png' --chunk 3",
                                "SLURM_ARRAY_TASK_MIN=1 SLURM_ARRAY_TASK_ID=" + std::to_string(id));
        INFO(render.err);
        REQUIRE(render.code == 0);
    }
    for (int f = 1; f <= 8; ++f) {
        pyre::test::require_same_grids(dir / frame("one", f, "vdb"), dir / frame("farm", f, "vdb"));
        pyre::test::require_same_pixels(dir / frame("one", f, "png"), dir / frame("farm", f, "png"));
    }
    // The metered exposure is the same number in every task's frames.
    pyre::ImageMetadata first, last;
    pyre::read_rgb_image((dir / "farm/fire.0001.png").string(), &first);
    pyre::read_rgb_image((dir / "farm/fire.0008.png").string(), &last);
    const auto value = [](const pyre::ImageMetadata& m, const std::string& key) {
        for (const auto& [k, v] : m)
            if (k == key) return v;
        return std::string();
    };
    CHECK(!value(first, "pyre:exposure_EV").empty());
    CHECK(value(first, "pyre:exposure_EV") == value(last, "pyre:exposure_EV"));
    CHECK(value(first, "pyre:output_key").size() == 16);
}

TEST_CASE("farm tasks skip complete current frames and redo missing, cut-short and stale ones", "[cli][farm]") {
    const fs::path dir = simulated("skip");
    fs::create_directories(dir / "out");
    const std::string bake = bake_args + " -o 'out/fire.####.vdb'";
    const std::string render = render_args + " 'out/fire.####.vdb' -o 'out/fire.####.exr' --exposure 0";
    REQUIRE(run_pyre(dir, "-q " + bake).code == 0);
    REQUIRE(run_pyre(dir, "-q " + render).code == 0);
    const auto before = mtime(dir / "out/fire.0002.exr");
    const auto vdb_before = mtime(dir / "out/fire.0002.vdb");
    // A frame missing, one cut short.
    fs::remove(dir / "out/fire.0005.exr");
    fs::resize_file(dir / "out/fire.0007.exr", fs::file_size(dir / "out/fire.0007.exr") / 2);
    const Run again = run_pyre(dir, render);
    INFO(again.err);
    CHECK(again.code == 0);
    CHECK_THAT(again.err, Catch::Contains("frame(s) 1-4, 6, 8 already done"));
    CHECK(mtime(dir / "out/fire.0002.exr") == before);
    CHECK(fs::exists(dir / "out/fire.0005.exr"));
    CHECK_NOTHROW(pyre::read_rgb_image((dir / "out/fire.0007.exr").string()));
    // A chunk of the bake: done already.
    const Run chunk = run_pyre(dir, bake + " --chunk 4 --task-index 0");
    CHECK_THAT(chunk.err, Catch::Contains("frame(s) 1-4 already done"));
    CHECK(mtime(dir / "out/fire.0002.vdb") == vdb_before);
    fs::resize_file(dir / "out/fire.0003.vdb", fs::file_size(dir / "out/fire.0003.vdb") / 2);
    const Run cut = run_pyre(dir, bake + " --chunk 4 --task-index 0");
    CHECK_THAT(cut.err, Catch::Contains("frame(s) 1-2, 4 already done"));
    CHECK_NOTHROW(pyre::read_vdb((dir / "out/fire.0003.vdb").string()));
    // Another option: every frame is made again; --overwrite forces it.
    const Run other = run_pyre(dir, render + " --step 0.01");
    CHECK(other.code == 0);
    CHECK_THAT(other.err, !Catch::Contains("already done"));
    CHECK(mtime(dir / "out/fire.0002.exr") != before);
    const auto after_step = mtime(dir / "out/fire.0002.exr");
    const Run forced = run_pyre(dir, render + " --step 0.01 --overwrite");
    CHECK_THAT(forced.err, !Catch::Contains("already done"));
    CHECK(mtime(dir / "out/fire.0002.exr") != after_step);
    // An input changed: the frames made from it are stale.
    REQUIRE(run_pyre(dir, "-q " + bake + " --adapt none --chunk 4 --task-index 1").code == 0);
    const Run stale = run_pyre(dir, render + " --step 0.01");
    CHECK_THAT(stale.err, Catch::Contains("frame(s) 1-4 already done"));
}

TEST_CASE("a farm task names the frames that failed and makes the others", "[cli][farm]") {
    const fs::path dir = simulated("failures");
    fs::create_directories(dir / "out");
    // A directory where frame 5's image goes: its rename fails.
    fs::create_directories(dir / "out/fire.0005.png" / "x");
    const Run r = run_pyre(dir, "-q " + bake_args + " -o 'out/fire.####.vdb'");
    REQUIRE(r.code == 0);
    const Run render = run_pyre(dir, "-q render --frames 1-8 --width 24 --height 36 --exposure 0 'out/fire.####.vdb' "
                                     "-o 'out/fire.####.png' --chunk 3 --task-index 1");
    INFO(render.err);
    CHECK(render.code == 4);
    CHECK_THAT(render.err, Catch::Contains("out/fire.0005.png") && Catch::Contains("1 of 3 frame(s) failed: 5"));
    CHECK(fs::exists(dir / "out/fire.0004.png"));
    CHECK(fs::exists(dir / "out/fire.0006.png"));
}

TEST_CASE("two tasks given the same frame leave it whole", "[cli][farm]") {
    const fs::path dir = simulated("same_frame");
    fs::create_directories(dir / "out");
    const std::string bake = bake_args + " -o 'out/fire.####.vdb' --adapt none --chunk 2 --task-index 1 --overwrite";
    REQUIRE(run_pyre(dir, "-q " + bake).code == 0);
    fs::copy_file(dir / "out/fire.0003.vdb", dir / "reference.vdb");
    // Four writers of frames 3-4 at once, three times over.
    for (int round = 0; round < 3; ++round) {
        std::string both = "cd '" + dir.string() + "' && ( ";
        for (int k = 0; k < 4; ++k)
            both += "'" + std::string(PYRE_BINARY) + "' -q --threads 1 " + bake + " & ";
        both += "wait )";
        REQUIRE(std::system(both.c_str()) == 0);
        pyre::test::require_same_grids(dir / "reference.vdb", dir / "out/fire.0003.vdb");
    }
    for (const auto& e : fs::directory_iterator(dir / "out"))
        CHECK(e.path().filename().string().find("pyre-tmp") == std::string::npos);
}

TEST_CASE("a farm task names with --pending the frames it would make, and grids written again unchanged stay current",
          "[cli][farm]") {
    const fs::path dir = simulated("pending");
    fs::create_directories(dir / "out");
    const std::string bake = bake_args + " -o 'out/fire.####.vdb'";
    const std::string render = render_args + " 'out/fire.####.vdb' -o 'out/fire.####.exr' --exposure 0";
    REQUIRE(run_pyre(dir, "-q " + bake).code == 0);
    REQUIRE(run_pyre(dir, "-q " + render).code == 0);
    fs::remove(dir / "out/fire.0005.exr");
    fs::resize_file(dir / "out/fire.0007.exr", fs::file_size(dir / "out/fire.0007.exr") / 2);
    const Printed pending = run_pyre_printed(dir, "-q " + render + " --pending");
    INFO(pending.err);
    CHECK(pending.code == 0);
    CHECK(pending.out == "5 7\n");
    CHECK(!fs::exists(dir / "out/fire.0005.exr"));  // it made none
    CHECK(run_pyre_printed(dir, "-q " + bake + " --pending").out == "\n");
    CHECK(run_pyre_printed(dir, "-q " + render + " --chunk 4 --task-index 0 --pending").out == "\n");
    CHECK(run_pyre_printed(dir, "-q " + render + " --chunk 4 --task-index 1 --pending").out == "5 7\n");
    CHECK(run_pyre_printed(dir, "-q " + render + " --step 0.01 --pending").out == "1 2 3 4 5 6 7 8\n");
    // Baked again with the same options: the same grids in files that differ in their
    // header's UUID alone; the images made from them are still current.
    fs::copy_file(dir / "out/fire.0002.vdb", dir / "before.vdb");
    REQUIRE(run_pyre(dir, "-q " + bake + " --overwrite").code == 0);
    std::ifstream a(dir / "before.vdb", std::ios::binary), b(dir / "out/fire.0002.vdb", std::ios::binary);
    const std::string bytes_a((std::istreambuf_iterator<char>(a)), {}), bytes_b((std::istreambuf_iterator<char>(b)), {});
    REQUIRE(bytes_a.size() == bytes_b.size());
    CHECK(bytes_a != bytes_b);
    CHECK(bytes_a.substr(57) == bytes_b.substr(57));  // past the header's UUID
    CHECK(run_pyre_printed(dir, "-q " + render + " --pending").out == "5 7\n");
    // One file has no frames to choose.
    const Printed single = run_pyre_printed(dir, "-q render out/fire.0001.vdb -o one.exr --pending");
    CHECK(single.code == 2);
    CHECK_THAT(single.err, Catch::Contains("--pending needs a frame pattern"));
}

TEST_CASE("a survey made once gives every farm task one machine's white and exposure, bit for bit", "[cli][farm]") {
    const fs::path dir = simulated("survey");
    for (const char* d : {"one", "farm"}) fs::create_directories(dir / d);
    REQUIRE(run_pyre(dir, "-q " + bake_args + " -o 'one/fire.####.vdb'").code == 0);
    REQUIRE(run_pyre(dir, "-q " + render_args + " 'one/fire.####.vdb' -o 'one/fire.####.png'").code == 0);
    // The surveys alone: a file each, no frame made.
    const Run white = run_pyre(dir, bake_args + " -o 'farm/fire.####.vdb' --survey bake.survey --survey-only");
    INFO(white.err);
    REQUIRE(white.code == 0);
    CHECK_THAT(read_text(dir / "bake.survey"), Catch::Contains("adapting_white_K = "));
    CHECK(!fs::exists(dir / "farm/fire.0001.vdb"));
    for (int task : {1, 0}) {
        const Run r = run_pyre(dir, bake_args + " -o 'farm/fire.####.vdb' --survey bake.survey --chunk 4 --task-index " +
                                        std::to_string(task));
        INFO(r.err);
        REQUIRE(r.code == 0);
        CHECK_THAT(r.err, Catch::Contains("auto adaptation from bake.survey") && !Catch::Contains("auto adaptation: "));
    }
    const std::string render = render_args + " 'farm/fire.####.vdb' -o 'farm/fire.####.png' --survey render.survey";
    REQUIRE(run_pyre(dir, "-q " + render + " --survey-only").code == 0);
    CHECK(!fs::exists(dir / "farm/fire.0001.png"));
    for (int task : {1, 0}) {
        const Run r = run_pyre(dir, render + " --chunk 4 --task-index " + std::to_string(task));
        INFO(r.err);
        REQUIRE(r.code == 0);
        CHECK_THAT(r.err, Catch::Contains("exposure auto from render.survey") && !Catch::Contains("metering pass"));
    }
    for (int f = 1; f <= 8; ++f) {
        pyre::test::require_same_grids(dir / frame("one", f, "vdb"), dir / frame("farm", f, "vdb"));
        pyre::test::require_same_pixels(dir / frame("one", f, "png"), dir / frame("farm", f, "png"));
    }
    // A survey of other inputs is not used: the task surveys again and rewrites it.
    const std::string kept = read_text(dir / "render.survey");
    {
        std::string other = kept;
        other.replace(other.find("key = ") + 6, 16, "0123456789abcdef");
        std::ofstream(dir / "render.survey", std::ios::trunc) << other;
    }
    fs::remove(dir / "farm/fire.0002.png");
    const Run again = run_pyre(dir, render + " --chunk 4 --task-index 0");
    CHECK_THAT(again.err, !Catch::Contains("exposure auto from") && Catch::Contains("exposure auto:"));
    CHECK(read_text(dir / "render.survey") == kept);
    pyre::test::require_same_pixels(dir / frame("one", 2, "png"), dir / frame("farm", 2, "png"));
    // The right key with a damaged value (cut short, not a number, out of range): never
    // used, surveyed again and rewritten; the frames stay one machine's.
    const std::string kept_white = read_text(dir / "bake.survey");
    for (const std::string& value : {std::string(""), std::string("nan"), std::string("1e9")}) {
        std::string damaged = kept_white;
        damaged.replace(damaged.find("adapting_white_K = ") + 19, std::string::npos, value + "\n");
        std::ofstream(dir / "bake.survey", std::ios::trunc) << damaged;
        fs::remove(dir / "farm/fire.0003.vdb");
        const Run r = run_pyre(dir, bake_args + " -o 'farm/fire.####.vdb' --survey bake.survey --chunk 4 --task-index 0");
        INFO(value << "\n" << r.err);
        CHECK(r.code == 0);
        CHECK_THAT(r.err, Catch::Contains("records no valid adapting white: surveyed again"));
        CHECK(read_text(dir / "bake.survey") == kept_white);
        pyre::test::require_same_grids(dir / frame("one", 3, "vdb"), dir / frame("farm", 3, "vdb"));
    }
    for (const std::string& value : {std::string("nan"), std::string("1e308")}) {
        std::string damaged = kept;
        const auto at = damaged.find("exposure_EV = ") + 14;
        damaged.replace(at, damaged.find('\n', at) - at, value);
        std::ofstream(dir / "render.survey", std::ios::trunc) << damaged;
        fs::remove(dir / "farm/fire.0002.png");
        const Run r = run_pyre(dir, render + " --chunk 4 --task-index 0");
        INFO(value << "\n" << r.err);
        CHECK(r.code == 0);
        CHECK_THAT(r.err, Catch::Contains("records no valid exposure: metered again"));
        CHECK(read_text(dir / "render.survey") == kept);
        pyre::test::require_same_pixels(dir / frame("one", 2, "png"), dir / frame("farm", 2, "png"));
    }
}

TEST_CASE("farm slurm refuses a sequence with missing frames before it writes anything", "[cli][farm][errors]") {
    const fs::path dir = simulated("chain_inputs");
    fs::remove(dir / "sim/fire.0003.vdb");
    fs::remove(dir / "sim/fire.0006.vdb");
    fs::remove(dir / "sim/fire.0007.vdb");
    fs::create_directories(dir / "sim/fire.0007.vdb");  // a directory in a frame's place
    for (const char* estimate : {"", " --no-estimate"}) {
        const Run r = run_pyre(dir, std::string("-q farm slurm -o job --sequence 'sim/fire.####.vdb' --frames 1-8") + estimate);
        INFO(r.err);
        CHECK(r.code == 3);
        CHECK_THAT(r.err, Catch::Contains("3 of 8 frame(s) of --frames 1-8 are missing or not regular files: 3, 6-7") &&
                              Catch::Contains("sim/fire.0003.vdb"));
        CHECK(!fs::exists(dir / "job"));
    }
    // A range beyond the scene: refused, and no job folder left behind.
    CHECK(run_pyre(dir, "-q farm slurm -o job2 --frames 1-100").code == 2);
    CHECK(!fs::exists(dir / "job2"));
    // A frame that is not a VDB file: found up front too.
    fs::remove_all(dir / "sim/fire.0007.vdb");
    for (int f : {3, 6, 7}) fs::copy_file(dir / "sim/fire.0008.vdb", dir / frame("sim", f, "vdb"));
    { std::ofstream(dir / "sim/fire.0005.vdb", std::ios::trunc) << "not a vdb"; }
    const Run not_vdb = run_pyre(dir, "-q farm slurm -o job3 --sequence 'sim/fire.####.vdb' --frames 1-8");
    CHECK(not_vdb.code == 3);
    CHECK_THAT(not_vdb.err, Catch::Contains("1 of 8 frame(s) of --frames 1-8 are not OpenVDB files") &&
                                Catch::Contains("sim/fire.0005.vdb"));
    CHECK(!fs::exists(dir / "job3"));
    // An option the first frame's render refuses: its own message and exit code, and no
    // job folder left behind.
    fs::copy_file(dir / "sim/fire.0008.vdb", dir / "sim/fire.0005.vdb", fs::copy_options::overwrite_existing);
    const Run bad = run_pyre(dir, "-q farm slurm -o job4 --sequence 'sim/fire.####.vdb' --frames 1-8 "
                                  "--render-args '--bogus 3'");
    INFO(bad.err);
    CHECK(bad.code == 2);
    CHECK_THAT(bad.err, Catch::Contains("timing the first frame") && Catch::Contains("--bogus") &&
                            !Catch::Contains("Run with --help"));
    CHECK(!fs::exists(dir / "job4"));
    // Written again into the same folder: said, even with -q.
    const std::string chain = "-q farm slurm -o job5 --sequence 'sim/fire.####.vdb' --frames 1-8 --no-estimate";
    const Run first = run_pyre(dir, chain);
    REQUIRE(first.code == 0);
    CHECK_THAT(first.err, !Catch::Contains("held a job chain"));
    const Run second = run_pyre(dir, chain);
    CHECK(second.code == 0);
    CHECK_THAT(second.err, Catch::Contains("held a job chain: its scripts are written anew"));
}

TEST_CASE("farm options refuse what cannot be divided, naming the option", "[cli][farm][errors]") {
    const fs::path dir = pyre::test::scratch_dir("farm_cli_errors");
    struct Case {
        std::string args, env, message;
    };
    const Case cases[] = {
        {"bake builtin:fire -o o.vdb --chunk 2 --task-index 0", "", "--chunk needs a frame pattern and --frames"},
        {"bake 'in.####.vdb' -o 'o.####.vdb' --frames 1-8 --chunk 3 --task-index 3", "",
         "--task-index 3: frames 1-8 in chunks of 3 make tasks 0-2"},
        {"render 'in.####.vdb' -o 'o.####.png' --frames 1-8 --chunk 3", "", "--chunk without --task-index"},
        {"render 'in.####.vdb' -o 'o.####.png' --frames 1-8 --chunk 3", "SLURM_ARRAY_TASK_ID=x",
         "$SLURM_ARRAY_TASK_ID 'x': not a task number"},
        {"render 'in.####.vdb' -o 'o.####.png' --frames 1-8 --task-index 1", "", "--task-index needs --chunk"},
        {"bake 'in.####.vdb' -o 'o.####.vdb' --frames 1-8 --chunk 0", "", "--chunk"},
        {"farm slurm -o job --sequence in.vdb --frames 1-8", "", "--sequence 'in.vdb': not a frame pattern"},
        {"farm slurm -o job --sequence 'in.####.vdb'", "", "--sequence needs --frames A-B"},
        {"farm slurm -o job --frames 1-100", "", "--frames 1-100: the scene has 48 frames"},
        {"farm slurm -o job --format tiff", "", "--format 'tiff': expected png or exr"},
    };
    for (const Case& c : cases) {
        const Run r = run_pyre(dir, "-q " + c.args, c.env);
        INFO(c.args << "\n" << r.err);
        CHECK(r.code == 2);
        CHECK_THAT(r.err, Catch::Contains(c.message));
    }
}
