// The job chain's scripts as written, without Slurm: dependencies, array and throttle,
// requests, the site's lines, the explicit task index, sequences without a simulation.
#include "farm/frame_estimate.hpp"
#include "farm/slurm_chain.hpp"

#include <catch2/catch.hpp>

#include <map>

using namespace pyre::farm;

namespace {

ChainSpec spec_of_8_frames() {
    ChainSpec s;
    s.pyre = "/opt/pyre/bin/pyre";
    s.dir = "/shared/shot 1";
    s.frames = {1, 8};
    s.chunk = 3;
    s.throttle = 2;
    s.threads = 4;
    s.partition = "render";
    s.account = "vfx";
    s.sbatch_lines = {"--qos=low"};
    s.render_args = "--width 960 --height 540";
    s.bake.memory_bytes = 300ull << 20;
    s.bake.minutes = 7;
    s.bake.basis = "frame 1 baked in 0.4 s";
    return s;
}

std::map<std::string, std::string> files_of(const ChainSpec& s) {
    std::map<std::string, std::string> files;
    for (const ChainFile& f : slurm_chain(s)) files[f.name] = f.text;
    return files;
}

}  // namespace

TEST_CASE("the chain simulates once, then bakes and renders in arrays, render after the whole bake", "[farm][unit]") {
    const auto files = files_of(spec_of_8_frames());
    REQUIRE(files.size() == 8);  // farm.env, 5 job scripts, submit.sh, resubmit.sh
    const std::string& bake = files.at("bake.sbatch");
    CHECK_THAT(bake, Catch::Contains("#SBATCH --array=0-2%2\n") && Catch::Contains("#SBATCH --mem=300M\n") &&
                         Catch::Contains("#SBATCH --time=7\n") && Catch::Contains("#SBATCH --cpus-per-task=4\n") &&
                         Catch::Contains("#SBATCH --partition=render\n") && Catch::Contains("#SBATCH --account=vfx\n") &&
                         Catch::Contains("#SBATCH --qos=low\n") && Catch::Contains("# request: frame 1 baked in 0.4 s") &&
                         Catch::Contains("#SBATCH --output=/shared/shot 1/logs/bake-%A_%a.log") &&
                         Catch::Contains("--task-index \"$SLURM_ARRAY_TASK_ID\""));
    CHECK_THAT(files.at("simulate.sbatch"), Catch::Contains("#SBATCH --requeue") && Catch::Contains("--resume"));
    const std::string& submit = files.at("submit.sh");
    // The surveys once: the white before the bake array, the exposure after it.
    CHECK_THAT(submit, Catch::Contains("bake_survey=$(submit --dependency=afterok:$sim bake-survey.sbatch)") &&
                           Catch::Contains("bake=$(submit --dependency=afterok:$bake_survey bake.sbatch)") &&
                           Catch::Contains("--dependency=afterok:$bake render-survey.sbatch") &&
                           Catch::Contains("--dependency=afterok:$render_survey render.sbatch") &&
                           !Catch::Contains("aftercorr") &&  // a render task reads every frame's bake
                           Catch::Contains("squeue -j") && Catch::Contains("sacct -j"));
    CHECK_THAT(files.at("bake-survey.sbatch"), Catch::Contains("--survey \"$BAKE_SURVEY\" --survey-only") &&
                                                   !Catch::Contains("--array"));
    CHECK_THAT(files.at("render-survey.sbatch"), Catch::Contains("--survey \"$RENDER_SURVEY\" --survey-only"));
    CHECK_THAT(bake, Catch::Contains("--survey \"$BAKE_SURVEY\""));
    CHECK_THAT(files.at("render.sbatch"), Catch::Contains("--survey \"$RENDER_SURVEY\""));
    const std::string& env = files.at("farm.env");
    CHECK_THAT(env, Catch::Contains("DIR='/shared/shot 1'") && Catch::Contains("TASKS=3 ") &&
                        Catch::Contains("RENDER_ARGS=(--width 960 --height 540)"));
    // pyre itself says which frames are still to make (--pending), not the files' presence.
    CHECK_THAT(files.at("resubmit.sh"), Catch::Contains("pending render \"$BAKED\" -o \"$IMAGES\" \"${RENDER_ARGS[@]}\"") &&
                                            Catch::Contains("--frames \"$FRAMES\" --pending") &&
                                            Catch::Contains("exec ./submit.sh"));
    // Refused while jobs of the chain are queued (a second chain would run), and what it
    // submits is listed in jobs for the next time.
    CHECK_THAT(files.at("resubmit.sh"), Catch::Contains("squeue -h -j \"$ids\"") &&
                                            Catch::Contains("still in the queue") && Catch::Contains("\" >> jobs"));
}

TEST_CASE("a sequence is baked without a simulation, then rendered and validated", "[farm][unit]") {
    ChainSpec s = spec_of_8_frames();
    s.sequence = "/shared/cache/smoke.####.vdb";
    s.throttle = 0;
    s.validate = true;
    const auto files = files_of(s);
    CHECK(files.count("simulate.sbatch") == 0);
    CHECK(files.count("validate.sbatch") == 1);
    CHECK_THAT(files.at("farm.env"), Catch::Contains("INPUT='/shared/cache/smoke.%04d.vdb'"));
    CHECK_THAT(files.at("bake.sbatch"), Catch::Contains("#SBATCH --array=0-2\n"));
    CHECK_THAT(files.at("submit.sh"), Catch::Contains("bake_survey=$(submit bake-survey.sbatch)") &&
                                          Catch::Contains("--dependency=afterok:$render_survey render.sbatch") &&
                                          Catch::Contains("--dependency=afterok:$bake validate.sbatch") &&
                                          !Catch::Contains("aftercorr"));
    // EXR images are raw (no metered exposure): no render survey.
    s.image_extension = "exr";
    const auto exr = files_of(s);
    CHECK(exr.count("render-survey.sbatch") == 0);
    CHECK_THAT(exr.at("submit.sh"), Catch::Contains("--dependency=afterok:$bake render.sbatch"));
    CHECK_THAT(exr.at("render.sbatch"), !Catch::Contains("--survey"));
    CHECK_THAT(files.at("resubmit.sh"), !Catch::Contains("submit.sh\n") &&
                                            Catch::Contains("pending validate povray \"$BAKED\" -o \"$VALIDATED\""));
}

TEST_CASE("shell quoting, printf patterns and memory estimates", "[farm][unit]") {
    CHECK(shell_quote("it's") == "'it'\\''s'");
    CHECK(printf_pattern("a/fire.####.vdb") == "a/fire.%04d.vdb");
    CHECK(printf_pattern("a/fire.%03d.vdb") == "a/fire.%03d.vdb");
    CHECK(parse_memory_estimate("pyre bake: about 76 MiB of memory at peak (estimated)\n") == 76ull << 20);
    CHECK(parse_memory_estimate("about 1.5 GiB of memory at peak (estimated)") == 3ull << 29);
    CHECK(parse_memory_estimate("nothing") == 0);
}
