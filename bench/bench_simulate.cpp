// Times pyre's fire solver (FireSolver::advance_frame, no file output) on a burner
// set up like the Mantaflow peer's (bench/peers/mantaflow_fire.py): a sphere of fuel
// near the floor of an NX x NY x NZ box of cell size DX. Prints one JSON line.
//
//   bench_simulate [--cells NX NY NZ] [--dx M] [--fps F] [--frames N] [--upres U]
//                  [--write-scene PATH]
//
// --write-scene writes the scene simulated as a scene file (and exits), so that
// `pyre simulate` can be timed on exactly the same set-up with output.
#include "pyre/core/error.hpp"
#include "sim/fire_solver.hpp"
#include "scene/scene_file.hpp"

#include <sys/resource.h>

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

namespace {

struct Options {
    int cells[3] = {64, 128, 64};
    double dx_m = 1.0 / 32.0;
    double fps = 24.0;
    int frames = 24;
    int upres = 1;
    double cfl = 0.0;                 // 0: the default scene's
    double pressure_tolerance = 0.0;  // 0: the default scene's
    std::string write_scene;
};

[[noreturn]] void usage(const char* why) {
    std::fprintf(stderr,
                 "bench_simulate: %s\nusage: bench_simulate [--cells NX NY NZ] [--dx M] [--fps F] [--frames N] "
                 "[--upres U] [--cfl C] [--pressure-tolerance R] [--write-scene PATH]\n",
                 why);
    std::exit(2);
}

Options parse(int argc, char** argv) {
    Options o;
    for (int i = 1; i < argc; ++i) {
        const auto need = [&](int n) {
            if (i + n >= argc) usage((std::string(argv[i]) + " needs a value").c_str());
        };
        if (!std::strcmp(argv[i], "--cells")) {
            need(3);
            for (int a = 0; a < 3; ++a) o.cells[a] = std::atoi(argv[++i]);
        } else if (!std::strcmp(argv[i], "--dx")) {
            need(1);
            o.dx_m = std::atof(argv[++i]);
        } else if (!std::strcmp(argv[i], "--fps")) {
            need(1);
            o.fps = std::atof(argv[++i]);
        } else if (!std::strcmp(argv[i], "--frames")) {
            need(1);
            o.frames = std::atoi(argv[++i]);
        } else if (!std::strcmp(argv[i], "--upres")) {
            need(1);
            o.upres = std::atoi(argv[++i]);
        } else if (!std::strcmp(argv[i], "--cfl")) {
            need(1);
            o.cfl = std::atof(argv[++i]);
        } else if (!std::strcmp(argv[i], "--pressure-tolerance")) {
            need(1);
            o.pressure_tolerance = std::atof(argv[++i]);
        } else if (!std::strcmp(argv[i], "--write-scene")) {
            need(1);
            o.write_scene = argv[++i];
        } else {
            usage((std::string("unknown option ") + argv[i]).c_str());
        }
    }
    return o;
}

// The default scene's physics on the peer's geometry: a sphere of radius 0.12 x the
// narrower horizontal side, its centre at 10 % of the height (peer script).
pyre::sim::Scene bench_scene(const Options& o) {
    pyre::sim::Scene s = pyre::sim::default_scene();
    s.name = "bench";
    for (int a = 0; a < 3; ++a) s.cells[a] = o.cells[a];
    s.cell_size_m = o.dx_m;
    s.scalar_upres = o.upres;
    s.fps = o.fps;
    s.duration_s = o.frames / o.fps;
    s.checkpoint_every_frames = 0;
    if (o.cfl > 0.0) s.cfl = o.cfl;
    if (o.pressure_tolerance > 0.0) s.pressure_tolerance = o.pressure_tolerance;
    const double sx = o.cells[0] * o.dx_m, sy = o.cells[1] * o.dx_m, sz = o.cells[2] * o.dx_m;
    pyre::sim::FuelSource src = s.sources.at(0);
    src.shape = pyre::sim::SourceShape::Sphere;
    src.centre_m = {0.5 * sx, 0.1 * sy, 0.5 * sz};
    src.radius_m = 0.12 * std::min(sx, sz);
    s.sources = {src};
    // Checked like a scene file.
    return pyre::sim::parse_scene(pyre::sim::scene_to_toml(s), "bench scene");
}

}  // namespace

int main(int argc, char** argv) {
    const Options o = parse(argc, argv);
    try {
        const pyre::sim::Scene scene = bench_scene(o);
        if (!o.write_scene.empty()) {
            std::ofstream(o.write_scene) << pyre::sim::scene_to_toml(scene);
            return 0;
        }
        // Timed from the solver's construction (its grids' allocation), as the peer's
        // first frame allocates its grids.
        const auto t0 = std::chrono::steady_clock::now();
        pyre::sim::FireSolver solver(scene);
        std::vector<pyre::sim::StepStats> stats;
        std::vector<double> frame_wall_s;
        for (int f = 0; f < o.frames; ++f) {
            const auto tf = std::chrono::steady_clock::now();
            stats.push_back(solver.advance_frame());
            frame_wall_s.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - tf).count());
        }
        const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::string frames_json;
        for (double w : frame_wall_s) frames_json += (frames_json.empty() ? "" : ",") + std::to_string(w);

        long substeps = 0, iterations_sum = 0;
        int iterations_max = 0;
        double residual_max = 0.0;
        for (const auto& st : stats) {
            substeps += st.substeps;
            iterations_sum += st.pressure_iterations_max;
            iterations_max = std::max(iterations_max, st.pressure_iterations_max);
            residual_max = std::max(residual_max, st.pressure_residual_max);
        }
        rusage usage{};
        getrusage(RUSAGE_SELF, &usage);
        const double sim_s = o.frames / o.fps;
        std::printf(
            "{\"solver\":\"pyre\",\"cells\":[%d,%d,%d],\"upres\":%d,\"dx_m\":%.9g,\"frames\":%d,\"fps\":%g,"
            "\"threads\":%d,\"wall_s\":%.3f,\"s_per_frame\":%.4f,\"s_per_sim_second\":%.3f,\"cfl\":%g,"
            "\"substeps_per_frame\":%.2f,\"pressure_tolerance\":%g,\"mgpcg_iterations_max\":%d,"
            "\"mgpcg_iterations_mean_of_frame_max\":%.2f,\"pressure_residual_max\":%.3g,\"peak_rss_MiB\":%.1f,"
            "\"frame_wall_s\":[%s]}\n",
            o.cells[0], o.cells[1], o.cells[2], o.upres, o.dx_m, o.frames, o.fps, omp_get_max_threads(), wall_s,
            wall_s / o.frames, wall_s / sim_s, scene.cfl, double(substeps) / o.frames, scene.pressure_tolerance,
            iterations_max, double(iterations_sum) / o.frames, residual_max, usage.ru_maxrss / 1024.0,
            frames_json.c_str());
    } catch (const pyre::Error& e) {
        std::fprintf(stderr, "bench_simulate: %s\n", e.what());
        return static_cast<int>(e.kind());
    }
    return 0;
}
