#include "farm/slurm_chain.hpp"

#include "pyre/core/memory_limit.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <regex>

namespace pyre::farm {

namespace {

// The `#SBATCH` lines every job of the chain shares: its name, log, request and the
// site's partition, account and extra lines.
std::string sbatch_header(const ChainSpec& s, const std::string& name, const std::string& log,
                          const StageRequest& request) {
    std::string h = fmt::format("#SBATCH --job-name=pyre-{}\n#SBATCH --output={}/logs/{}\n", name, s.dir, log);
    h += fmt::format("#SBATCH --cpus-per-task={}\n", s.threads);
    h += fmt::format("#SBATCH --mem={}M\n", std::max<std::uint64_t>(1, (request.memory_bytes + (1 << 20) - 1) >> 20));
    h += fmt::format("#SBATCH --time={}\n", std::max(1, request.minutes));
    if (!s.partition.empty()) h += fmt::format("#SBATCH --partition={}\n", s.partition);
    if (!s.account.empty()) h += fmt::format("#SBATCH --account={}\n", s.account);
    for (const std::string& line : s.sbatch_lines) h += "#SBATCH " + line + "\n";
    if (!request.basis.empty()) h += "# request: " + request.basis + "\n";
    return h;
}

std::string array_line(const ChainSpec& s) {
    return fmt::format("#SBATCH --array=0-{}{}\n", chain_tasks(s) - 1, s.throttle > 0 ? fmt::format("%{}", s.throttle) : "");
}

// One array stage: each task runs `command` on its chunk. The array counts tasks from 0,
// so the task is $SLURM_ARRAY_TASK_ID itself, also when resubmit.sh submits a few of
// them (pyre's default, ID - $SLURM_ARRAY_TASK_MIN, holds for whole arrays only).
std::string array_script(const ChainSpec& s, const std::string& name, const std::string& what,
                         const StageRequest& request, const std::string& command) {
    return "#!/bin/bash\n# pyre farm: " + what + "\n" + array_line(s) +
           sbatch_header(s, name, name + "-%A_%a.log", request) +
           "#SBATCH --kill-on-invalid-dep=yes\n"
           "set -euo pipefail\n"
           "source " + shell_quote(s.dir + "/farm.env") + "\n"
           "echo \"pyre farm: " + name + " task $SLURM_ARRAY_TASK_ID on $(hostname)\"\n" +
           "exec " + command + "\n";
}

}  // namespace

std::string shell_quote(const std::string& text) {
    std::string q = "'";
    for (char c : text) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

std::string printf_pattern(const std::string& pattern) {
    std::smatch m;
    if (std::regex_search(pattern, m, std::regex("#+")))
        return m.prefix().str() + fmt::format("%0{}d", m.length(0)) + m.suffix().str();
    return pattern;
}

int chain_tasks(const ChainSpec& spec) { return cli::task_count(spec.frames, spec.chunk); }

std::vector<ChainFile> slurm_chain(const ChainSpec& s) {
    const bool simulate = s.sequence.empty();
    const std::string input = simulate ? s.dir + "/sim/fire.%04d.vdb" : printf_pattern(s.sequence);
    std::vector<ChainFile> files;

    std::string env = fmt::format(
        "# The job chain's settings, read by every script here (written by pyre farm slurm).\n"
        "# PYRE and the *_ARGS may be edited here. The others are also written into each\n"
        "# .sbatch's #SBATCH lines (--array, its throttle, --cpus-per-task): to change them, run\n"
        "# pyre farm slurm again.\n"
        "DIR={}\nPYRE={}\nTHREADS={}            # --cpus-per-task of every job, pyre --threads\n"
        "FRAMES={}-{}\nFIRST={}\nLAST={}\nCHUNK={}              # frames per array task\n"
        "TASKS={}              # array tasks 0..TASKS-1: task I does frames FIRST+I*CHUNK ...\n"
        "THROTTLE={}           # array tasks at once (0: no limit)\n",
        shell_quote(s.dir), shell_quote(s.pyre), s.threads, s.frames.first, s.frames.last, s.frames.first,
        s.frames.last, s.chunk, chain_tasks(s), s.throttle);
    if (simulate) {
        env += "SCENE=(" + (s.scene.empty() ? std::string() : shell_quote(s.scene)) +
               ")            # empty: pyre's embedded default scene\nSIM=\"$DIR/sim\"\n";
    }
    env += "INPUT=" + (simulate ? std::string("\"$DIR/sim/fire.%04d.vdb\"") : shell_quote(input)) +
           "    # frames to bake\n"
           "BAKED=\"$DIR/bake/fire.%04d.vdb\"\n"
           "IMAGES=\"$DIR/render/fire.%04d." + s.image_extension + "\"\n"
           "# The sequence-wide surveys, made once (bake-survey.sbatch, render-survey.sbatch) and\n"
           "# read by every task: bake --adapt auto's white, a PNG sequence's metered exposure.\n"
           "BAKE_SURVEY=\"$DIR/bake.survey\"\n";
    const bool metered = s.image_extension == "png";
    if (metered) env += "RENDER_SURVEY=\"$DIR/render.survey\"\n";
    if (s.validate) env += "VALIDATED=\"$DIR/validate/%04d\"\n";
    env += "BAKE_ARGS=(" + s.bake_args + ")\nRENDER_ARGS=(" + s.render_args + ")\n";
    if (s.validate) env += "VALIDATE_ARGS=(" + s.validate_args + ")\n";
    files.push_back({"farm.env", env, false});

    if (simulate)
        files.push_back(
            {"simulate.sbatch",
             "#!/bin/bash\n# pyre farm: the simulation, one job (its frames follow each other in time). Requeued\n"
             "# (node failure, preemption) it continues after its last checkpoint: --resume.\n" +
                 sbatch_header(s, "simulate", "simulate-%j.log", s.simulate) +
                 "#SBATCH --requeue\n#SBATCH --open-mode=append\n"
                 "set -euo pipefail\nsource " + shell_quote(s.dir + "/farm.env") + "\n"
                 "exec \"$PYRE\" --threads \"$THREADS\" simulate \"${SCENE[@]}\" -o \"$SIM\" --frames \"$FRAMES\" --resume\n",
             true});
    const auto survey_script = [&](const std::string& name, const std::string& what, const StageRequest& request,
                                   const std::string& command) {
        return "#!/bin/bash\n# pyre farm: " + what + "\n" + sbatch_header(s, name, name + "-%j.log", request) +
               "#SBATCH --kill-on-invalid-dep=yes\nset -euo pipefail\nsource " + shell_quote(s.dir + "/farm.env") +
               "\nexec " + command + "\n";
    };
    files.push_back({"bake-survey.sbatch",
                     survey_script("bake-survey",
                                   "the adapting white of --adapt auto, surveyed once over FRAMES into BAKE_SURVEY "
                                   "(nothing to do when BAKE_ARGS give --adapt)",
                                   s.bake,
                                   "\"$PYRE\" --threads \"$THREADS\" bake \"$INPUT\" -o \"$BAKED\" --frames \"$FRAMES\" "
                                   "--survey \"$BAKE_SURVEY\" --survey-only \"${BAKE_ARGS[@]}\""),
                     true});
    files.push_back({"bake.sbatch",
                     array_script(s, "bake", "black-body emission, CHUNK frames a task; --adapt auto's white from "
                                             "BAKE_SURVEY (the whole range's, so the colours are one machine's)",
                                  s.bake,
                                  "\"$PYRE\" --threads \"$THREADS\" bake \"$INPUT\" -o \"$BAKED\" --frames \"$FRAMES\" "
                                  "--chunk \"$CHUNK\" --task-index \"$SLURM_ARRAY_TASK_ID\" --survey \"$BAKE_SURVEY\" "
                                  "\"${BAKE_ARGS[@]}\""),
                     true});
    if (metered)
        files.push_back({"render-survey.sbatch",
                         survey_script("render-survey",
                                       "the PNG sequence's one exposure, metered once over FRAMES into RENDER_SURVEY "
                                       "(nothing to do when RENDER_ARGS give --exposure)",
                                       s.render,
                                       "\"$PYRE\" --threads \"$THREADS\" render \"$BAKED\" -o \"$IMAGES\" --frames "
                                       "\"$FRAMES\" --survey \"$RENDER_SURVEY\" --survey-only \"${RENDER_ARGS[@]}\""),
                         true});
    files.push_back({"render.sbatch",
                     array_script(s, "render", std::string("images, CHUNK frames a task; the camera is the range's "
                                                           "first frame's") +
                                                   (metered ? ", the exposure RENDER_SURVEY's, as on one machine" : ""),
                                  s.render,
                                  "\"$PYRE\" --threads \"$THREADS\" render \"$BAKED\" -o \"$IMAGES\" --frames \"$FRAMES\" "
                                  "--chunk \"$CHUNK\" --task-index \"$SLURM_ARRAY_TASK_ID\" " +
                                      std::string(metered ? "--survey \"$RENDER_SURVEY\" " : "") +
                                      "\"${RENDER_ARGS[@]}\""),
                     true});
    if (s.validate)
        files.push_back({"validate.sbatch",
                         array_script(s, "validate", "the marcher against POV-Ray, CHUNK frames a task", s.validation,
                                      "\"$PYRE\" --threads \"$THREADS\" validate povray \"$BAKED\" -o \"$VALIDATED\" "
                                      "--frames \"$FRAMES\" --chunk \"$CHUNK\" --task-index \"$SLURM_ARRAY_TASK_ID\" \"${VALIDATE_ARGS[@]}\""),
                         true});

    // Render and validate wait for the whole bake: every task reads the range's first
    // frame (the camera) and a PNG sequence meters its one exposure on every frame, so a
    // task after its own bake task alone (aftercorr) starts on frames not yet baked.
    const std::string after_bake = "afterok";
    std::string submit =
        "#!/bin/bash\n# Submits the chain: " + std::string(simulate ? "simulate, then " : "") +
        "bake (" + std::string(simulate ? "after the simulation" : "the sequence") + "), then render" +
        (s.validate ? " and validate" : "") + " (" +
        "after the whole bake: each task reads the range's first frame, a PNG sequence all of them" +
        "). Job ids are appended to jobs.\n"
        "set -euo pipefail\nsource " + shell_quote(s.dir + "/farm.env") + "\ncd \"$DIR\"\nmkdir -p logs" +
        (simulate ? " sim" : "") + " bake render" + (s.validate ? " validate" : "") +
        "\nsubmit() { local id; id=$(sbatch --parsable \"$@\"); echo \"${id%%;*}\"; }\n";
    std::string ids;
    if (simulate) {
        submit += "sim=$(submit simulate.sbatch)\nbake_survey=$(submit --dependency=afterok:$sim bake-survey.sbatch)\n";
        ids = "$sim,$bake_survey,$bake,";
    } else {
        submit += "bake_survey=$(submit bake-survey.sbatch)\n";
        ids = "$bake_survey,$bake,";
    }
    submit += "bake=$(submit --dependency=afterok:$bake_survey bake.sbatch)\n";
    if (metered) {
        submit += "render_survey=$(submit --dependency=" + after_bake + ":$bake render-survey.sbatch)\n"
                  "render=$(submit --dependency=afterok:$render_survey render.sbatch)\n";
        ids += "$render_survey,$render";
    } else {
        submit += "render=$(submit --dependency=" + after_bake + ":$bake render.sbatch)\n";
        ids += "$render";
    }
    if (s.validate) {
        submit += "validate=$(submit --dependency=" + after_bake + ":$bake validate.sbatch)\n";
        ids += ",$validate";
    }
    submit += std::string("echo \"") + (simulate ? "simulate=$sim " : "") + "bake_survey=$bake_survey bake=$bake " +
              (metered ? "render_survey=$render_survey " : "") + "render=$render" +
              (s.validate ? " validate=$validate" : "") + "\" >> jobs\n" +
              "echo \"pyre farm: submitted " + (simulate ? "simulate $sim, " : "") +
              "bake $bake and render $render" + (s.validate ? " and validate $validate" : "") +
              " (arrays of $TASKS tasks, $CHUNK frame(s) each)\"\n"
              "echo \"  watch:      squeue -j " + ids + "\"\n"
              "command -v sacct >/dev/null && echo \"  accounting: sacct -j " + ids +
              " --format=JobID,State,Elapsed,MaxRSS,ExitCode\"\n"
              "echo \"  logs:       $DIR/logs/\"\n"
              "echo \"  afterwards: $DIR/resubmit.sh submits only the tasks with frames missing or stale\"\n";
    files.push_back({"submit.sh", submit, true});

    std::string resubmit =
        "#!/bin/bash\n# Submits again only the array tasks with a frame still to make: pyre itself says which\n"
        "# (--pending: output missing, cut short by a failed, cancelled or timed-out task, or made\n"
        "# from other options or inputs; the same check a task makes before it skips a frame).\n"
        "# Run it once the chain has left the queue.\n"
        "set -euo pipefail\nsource " + shell_quote(s.dir + "/farm.env") + "\ncd \"$DIR\"\n"
        "# Not while jobs of the chain (or of an earlier resubmission, all listed in jobs) are\n"
        "# still queued or running: their frames would be submitted twice.\n"
        "if [[ -f jobs ]] && command -v squeue >/dev/null; then\n"
        "  ids=$(grep -o '[0-9][0-9]*' jobs | paste -sd, -)\n"
        "  queued=$(squeue -h -j \"$ids\" 2>/dev/null || true)\n"
        "  if [[ -n $queued ]]; then\n"
        "    echo \"pyre farm: jobs of this chain are still in the queue (squeue -j $ids): run resubmit.sh once \"\\\n"
        "\"they have left it\" >&2\n    exit 1\n  fi\nfi\n"
        "# tasks FRAMES...: the comma list of the array tasks those frames belong to\n"
        "tasks() {\n  local f\n  for f in \"$@\"; do echo $(((f - FIRST) / CHUNK)); done | sort -nu | paste -sd, -\n}\n"
        "# pending COMMAND ARGS...: the tasks with a frame pyre would make\n"
        "pending() {\n  local frames\n  frames=$(\"$PYRE\" --quiet \"$@\" --frames \"$FRAMES\" --pending)\n"
        "  # shellcheck disable=SC2086\n  tasks $frames\n}\n"
        "all=0-$((TASKS - 1))\nthrottle() { ((THROTTLE > 0)) && echo \"%$THROTTLE\" || true; }\n"
        "submit() { local id; id=$(sbatch --parsable \"$@\"); echo \"${id%%;*}\"; }\n";
    if (simulate)
        resubmit += "# The simulation's frames: it writes each one atomically, so a frame there is complete.\n"
                    "for ((f = FIRST; f <= LAST; f++)); do\n"
                    "  if [[ ! -f $(printf \"$INPUT\" \"$f\") ]]; then\n"
                    "    echo \"pyre farm: simulated frame $f is missing: the whole chain again (the simulation resumes "
                    "from its checkpoint, complete frames are skipped)\"\n    exec ./submit.sh\n  fi\ndone\n";
    resubmit += "bake_tasks=$(pending bake \"$INPUT\" -o \"$BAKED\" \"${BAKE_ARGS[@]}\")\n"
                "# With frames to bake the later stages run again whole (below); else pyre says which.\n"
                "render_tasks=\n" + std::string(s.validate ? "validate_tasks=\n" : "") +
                "if [[ -z $bake_tasks ]]; then\n"
                "  render_tasks=$(pending render \"$BAKED\" -o \"$IMAGES\" \"${RENDER_ARGS[@]}\")\n";
    if (s.validate)
        resubmit += "  validate_tasks=$(pending validate povray \"$BAKED\" -o \"$VALIDATED\" \"${VALIDATE_ARGS[@]}\")\n";
    resubmit += "fi\n";
    resubmit += "after=()\nrender_after=()\nif [[ -n $bake_tasks ]]; then\n"
                "  # The survey first (its file is redone only when its inputs changed).\n"
                "  bake_survey=$(submit bake-survey.sbatch)\n"
                "  bake=$(submit --array=\"$bake_tasks$(throttle)\" --dependency=afterok:$bake_survey bake.sbatch)\n"
                "  echo \"pyre farm: bake tasks $bake_tasks again: job $bake\"\n"
                "  echo \"bake_survey=$bake_survey bake=$bake\" >> jobs\n"
                "  after=(--dependency=afterok:$bake)\n"
                "  render_after=(\"${after[@]}\")\n";
    if (metered)
        resubmit += "  render_survey=$(submit --dependency=afterok:$bake render-survey.sbatch)\n"
                    "  echo \"render_survey=$render_survey\" >> jobs\n"
                    "  render_after=(--dependency=afterok:$render_survey)\n";
    resubmit += "  # New bakes change the inputs of every image metered with them: all tasks, each\n"
                "  # skipping what is still current.\n"
                "  render_tasks=$all\n";
    if (s.validate) resubmit += "  validate_tasks=$all\n";
    resubmit += "fi\n"
                "if [[ -n $render_tasks ]]; then\n"
                "  render=$(submit --array=\"$render_tasks$(throttle)\" \"${render_after[@]}\" render.sbatch)\n"
                "  echo \"pyre farm: render tasks $render_tasks again: job $render\"\n"
                "  echo \"render=$render\" >> jobs\nfi\n";
    if (s.validate)
        resubmit += "if [[ -n $validate_tasks ]]; then\n"
                    "  validate=$(submit --array=\"$validate_tasks$(throttle)\" \"${after[@]}\" validate.sbatch)\n"
                    "  echo \"pyre farm: validate tasks $validate_tasks again: job $validate\"\n"
                    "  echo \"validate=$validate\" >> jobs\nfi\n";
    resubmit += "if [[ -z $bake_tasks && -z $render_tasks" + std::string(s.validate ? " && -z $validate_tasks" : "") +
                " ]]; then\n  echo \"pyre farm: every frame is there: nothing to resubmit\"\nfi\n";
    files.push_back({"resubmit.sh", resubmit, true});
    return files;
}

}  // namespace pyre::farm
