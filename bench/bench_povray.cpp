// pyre vs POV-Ray 3.7 on one RGB volume, in the same run, at equal accuracy: each
// renderer at the cheapest settings whose mean relative error against a converged
// reference (pyre's marcher at 1/16 voxel, float output) is <= --target-error:
// pyre at its largest step (8 voxels down, about √2 apart), POV-Ray at its fewest
// intervals (16 up, the same ratios), then samples per interval.
// Wall times include process start, loading the volume and writing the image; both
// are started alike (fork and exec, no shell): POV-Ray as `povray` on the exported
// scene, pyre as `pyre render IN.vdb -o OUT.exr --step S --half --medium M` (its default camera,
// which the exported scene reproduces; both write half-float EXR, POV-Ray's kind).
// Prints medians over --repeats runs and the ratio POV-Ray / pyre.
#include "validation/povray/dense_volume.hpp"
#include "validation/povray/image_compare.hpp"
#include "validation/povray/pov_scene.hpp"
#include "validation/povray/povray_runner.hpp"
#include "validation/povray/synthetic_volume.hpp"
#include "validation/povray/validation.hpp"
#include "pyre/core/error.hpp"
#include "pyre/openvdb/grid_io.hpp"
#include "pyre/medium/grid_medium.hpp"

#include <omp.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace pyre;
using namespace pyre::povray;

namespace {

struct Args {
    int size = 128, width = 512, height = 512, repeats = 5;
    double target_error_percent = 0.05;
    std::string work = "bench-povray";
    std::string pyre = PYRE_BINARY;  // the `pyre` command timed
    std::string medium = "auto";     // pyre render --medium (the sparse layout: "sparse")
};

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
}

double now_s() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// CPU seconds (user + system) of all waited-for child processes so far.
double children_cpu_s() {
    rusage u{};
    getrusage(RUSAGE_CHILDREN, &u);
    return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// `argv` as a process started the way POV-Ray is (fork and exec, no shell); returns
// its wall time, adds its CPU time to `cpu_s`. Throws when it fails.
double time_process(const std::vector<std::string>& argv, const std::string& directory,
                    std::vector<double>& cpu_s) {
    const double c0 = children_cpu_s();
    const std::string log = (fs::path(directory) / "pyre.log").string();
    const ProcessRun run = run_process(argv.front(), argv, directory, log);
    if (!WIFEXITED(run.status) || WEXITSTATUS(run.status) != 0)
        throw Error(ErrorKind::External, "benchmark process failed: " + argv.front() + " (see " + log + ")");
    cpu_s.push_back(children_cpu_s() - c0);
    return run.wall_s;
}

// POV-Ray on `scene`; returns its wall time, adds its CPU time to `cpu_s`.
double time_povray(const PovScene& scene, std::vector<double>& cpu_s) {
    const double c0 = children_cpu_s();
    const double wall = run_povray(scene).wall_s;
    cpu_s.push_back(children_cpu_s() - c0);
    return wall;
}

}  // namespace

int main(int argc, char** argv) {
    Args a;
    for (int i = 1; i < argc; ++i) {
        const std::string k = argv[i];
        auto next = [&]() -> std::string {
            if (i + 1 >= argc) {
                std::fprintf(stderr, "bench_povray: %s needs a value\n", k.c_str());
                std::exit(2);
            }
            return argv[++i];
        };
        if (k == "--size") a.size = std::stoi(next());
        else if (k == "--width") a.width = std::stoi(next());
        else if (k == "--height") a.height = std::stoi(next());
        else if (k == "--repeats") a.repeats = std::max(1, std::stoi(next()));
        else if (k == "--target-error") a.target_error_percent = std::stod(next());
        else if (k == "--medium") a.medium = next();
        else if (k == "--work") a.work = next();
        else if (k == "--pyre") a.pyre = next();
        else {
            std::fprintf(stderr,
                         "usage: bench_povray [--size N] [--width W] [--height H] [--repeats R] "
                         "[--target-error PCT] [--work DIR] [--pyre PATH] [--medium auto|dense|sparse]\n");
            return 2;
        }
    }
    try {
        fs::create_directories(a.work);
        a.work = fs::absolute(a.work).string();  // pyre runs inside it
        const std::string vdb = (fs::path(a.work) / "volume.vdb").string();
        SyntheticSpec spec;
        spec.kind = SyntheticKind::TurbulentFire;
        spec.size = a.size;
        {
            const VdbFile file = make_synthetic_volume(spec);
            write_vdb_atomic(vdb, openvdb::GridCPtrVec(file.grids.begin(), file.grids.end()), *file.metadata);
        }
        const GridMedium medium = load_medium(vdb, MediumOptions{});
        const Camera camera = default_camera(medium.bounds(), a.width, a.height);  // pyre render's default
        const double target = a.target_error_percent / 100.0;
        std::printf("bench povray: %d^3 RGB turbulent fire (4 fields), %d x %d, %d threads, target mean error <= %g %%\n",
                    a.size, a.width, a.height, omp_get_max_threads(), a.target_error_percent);

        double ref_s = 0.0;
        const Image reference = render_for_comparison(medium, camera, 1.0 / 16.0, &ref_s);
        std::printf("  reference: pyre at 1/16 voxel, %.1f s\n", ref_s);

        // pyre: `pyre render` at the largest step meeting the target.
        const std::string out = (fs::path(a.work) / "pyre.exr").string();
        const auto pyre_cmd = [&](double step_voxels) {
            char step_m[40];
            std::snprintf(step_m, sizeof step_m, "%.17g", step_voxels * medium.voxel_size_m());
            return std::vector<std::string>{a.pyre, "-q", "render", vdb, "-o", out, "--width",
                                            std::to_string(a.width), "--height",
                                            std::to_string(a.height), "--step", step_m, "--half",
                                            "--medium", a.medium};
        };
        double pyre_step = 0.0;
        ErrorMetrics pyre_m;
        std::vector<double> pyre_times, pyre_cpu, pov_cpu;
        for (double step : {8.0, 6.0, 4.0, 3.0, 2.0, 1.5, 1.0, 0.75, 0.5, 0.375, 0.25, 0.125}) {
            pyre_cpu.clear();
            const double t = time_process(pyre_cmd(step), a.work, pyre_cpu);
            const ErrorMetrics m = compare_images(read_linear_rgb(out), reference);
            std::printf("  pyre render --step %g voxel: mean %.4f %%, max %.4f %%, %.2f s\n", step,
                        100 * m.mean_relative, 100 * m.max_relative, t);
            if (m.mean_relative <= target) {
                pyre_step = step;
                pyre_m = m;
                pyre_times.push_back(t);
                break;
            }
        }
        if (pyre_step == 0.0) throw Error(ErrorKind::Numerical, "pyre did not reach the target at 1/8 voxel");

        // POV-Ray: intervals from its cheapest (16), then samples per interval, raised
        // until it meets the target (256 intervals is its limit).
        const fs::path pov_dir = fs::path(a.work) / "povray";
        fs::create_directories(pov_dir);
        const DenseVolume dense = dense_volume_from(medium);
        PovScene scene;
        PovSettings pov_settings;
        ErrorMetrics pov_m;
        std::vector<double> pov_times;
        double export_s = 0.0;
        const std::pair<int, int> pov_configs[] = {{16, 1},  {24, 1},  {32, 1},  {48, 1},  {64, 1},
                                                   {96, 1},  {128, 1}, {192, 1}, {256, 1}, {256, 2},
                                                   {256, 3}, {256, 4}, {256, 6}, {256, 8}};
        for (const auto& [intervals, samples] : pov_configs) {
            pov_settings.intervals = intervals;
            pov_settings.samples = samples;
            const double t0 = now_s();
            scene = write_povray_scene(dense, camera, pov_dir.string(), pov_settings, vdb);
            export_s = now_s() - t0;
            pov_cpu.clear();
            pov_times = {time_povray(scene, pov_cpu)};
            pov_m = compare_images(read_linear_rgb(scene.image_path()), reference);
            std::printf("  POV-Ray %d intervals x %d samples (step <= %.3g voxel): mean %.4f %%, max %.4f %%, %.2f s\n",
                        intervals, samples, scene.max_step_voxels, 100 * pov_m.mean_relative,
                        100 * pov_m.max_relative, pov_times[0]);
            if (pov_m.mean_relative <= target) break;
        }
        // The repeats alternate, so that the machine's drift reaches both alike.
        for (int r = 1; r < a.repeats; ++r) {
            pov_times.push_back(time_povray(scene, pov_cpu));
            pyre_times.push_back(time_process(pyre_cmd(pyre_step), a.work, pyre_cpu));
        }

        const double pov_s = median(pov_times), pyre_s = median(pyre_times);
        std::printf("\n  %-44s %12s %12s %10s %10s\n", "renderer (settings at equal error)", "mean err %", "max err %",
                    "wall s", "cpu s");
        std::printf("  %-44s %12.4f %12.4f %10.2f %10.2f\n",
                    ("POV-Ray 3.7, method 2, " + std::to_string(pov_settings.intervals) + " x " +
                     std::to_string(scene.samples) + " samples").c_str(),
                    100 * pov_m.mean_relative, 100 * pov_m.max_relative, pov_s, median(pov_cpu));
        char pyre_label[64];
        std::snprintf(pyre_label, sizeof pyre_label, "pyre render, step %g voxel", pyre_step);
        std::printf("  %-44s %12.4f %12.4f %10.2f %10.2f\n", pyre_label, 100 * pyre_m.mean_relative,
                    100 * pyre_m.max_relative, pyre_s, median(pyre_cpu));
        std::printf("  (wall times: medians of %d runs, process start to exit; POV-Ray's df3 export took %.2f s more)\n",
                    a.repeats, export_s);
        std::printf("  ratio POV-Ray / pyre: %.1fx wall (target >= 10x), %.1fx cpu\n", pov_s / pyre_s,
                    median(pov_cpu) / median(pyre_cpu));
        return 0;
    } catch (const Error& e) {
        std::fprintf(stderr, "bench_povray: error: %s\n", e.what());
        return static_cast<int>(e.kind());
    }
}
