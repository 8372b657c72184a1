// Render benchmark (README "Render benchmark"): samples per second in rgb and
// spectral-16 modes, the 1 → 2 thread speed-up, the default-scene-sized fire at
// 512×512 against `vdb_render` (OpenVDB tools, density only) in the same run, wall
// time including loading, and the wall methods' time and error against `exact`.
//
// usage: bench_render [--work DIR] [--repeats N] [--size W]
#include "procedural/procedural_fire.hpp"
#include "pyre/colour/colour_pipeline.hpp"
#include "pyre/bake/emission_baker.hpp"
#include "pyre/openvdb/grid_io.hpp"
#include "pyre/render/render.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace pyre;

namespace {

double now_s() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Process CPU time (all threads), to tell a slow machine from a shared one.
double cpu_s() {
    timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

double time_median(int repeats, const std::function<void()>& f) {
    std::vector<double> t;
    for (int k = 0; k < repeats; ++k) {
        const double a = now_s();
        f();
        t.push_back(now_s() - a);
    }
    return median(t);
}

// The project's procedural fire (the demo's volume: 64 × 128 × 64 voxels of 1/64 m over
// the default scene's 1 × 2 × 1 m box), baked with a fixed 1700 K adapting white.
std::string write_procedural_fire(const fs::path& dir) {
    initialize_vdb();
    ProceduralFire fire = make_procedural_fire(64);
    const ColourPipeline pipeline = ColourPipeline::embedded_default();
    BakeSettings bs;
    bs.adaptation.mode = Adaptation::Mode::Blackbody;
    bs.adaptation.temperature_K = 1700.0;
    bs.sigma_a_per_density_per_m = fire.sigma_a_per_density_per_m;
    const EmissionBaker baker(pipeline, bs, 1700.0);
    const BakedEmission baked = baker.bake(*fire.temperature, fire.density.get(), bs.sigma_a_per_density_per_m);
    openvdb::MetaMap meta = fire.metadata;
    baker.annotate(meta);
    const std::string path = (dir / "fire.vdb").string();
    write_vdb_atomic(path, {fire.temperature, fire.density, baked.emission}, meta);
    return path;
}

// The roof for a marcher on this machine right now: a bare dense float4 probe (one
// trilinear fetch of σa + RGB, exp and accumulation per sample) over the same number
// of threads, no camera, no box, no skipping. Returns samples per second.
double dense_probe_rate() {
    const int n = 128;
    std::vector<float> d(static_cast<std::size_t>(n) * n * n * 4);
    for (std::size_t i = 0; i < d.size(); ++i) d[i] = 0.001f * float(i % 977);
    long count = 0;
    double sink = 0.0;
    const double a = now_s();
#pragma omp parallel for schedule(dynamic, 4) reduction(+ : count, sink)
    for (int py = 0; py < 512; ++py)
        for (int px = 0; px < 512; ++px) {
            const float x = px * 0.24f, y = py * 0.24f;
            float z = 0.0f, T = 1.0f, L0 = 0.0f, L1 = 0.0f, L2 = 0.0f;
            for (int k = 0; k < 250; ++k) {
                z += 0.5f;
                const int ix = int(x), iy = int(y), iz = int(z) % (n - 1);
                const float fx = x - float(ix), fy = y - float(iy), fz = z - std::floor(z);
                const float* p = &d[((static_cast<std::size_t>(iz) * n + iy) * n + ix) * 4];
                float v[4];
                for (int c = 0; c < 4; ++c) {
                    const auto l = [](float u, float w, float t) { return u + t * (w - u); };
                    const std::size_t sy = std::size_t(n) * 4, sz = std::size_t(n) * n * 4;
                    const float c00 = l(p[c], p[c + 4], fx), c10 = l(p[c + sy], p[c + sy + 4], fx);
                    const float c01 = l(p[c + sz], p[c + sz + 4], fx), c11 = l(p[c + sz + sy], p[c + sz + sy + 4], fx);
                    v[c] = l(l(c00, c10, fy), l(c01, c11, fy), fz);
                }
                const float tau = std::exp(-v[0] * 0.004f);
                L0 += T * v[1];
                L1 += T * v[2];
                L2 += T * v[3];
                T *= tau;
                ++count;
            }
            sink += double(L0 + L1 + L2);
        }
    const double t = now_s() - a;
    if (sink == 42.0) std::printf(" ");
    return double(count) / t;
}

struct Run {
    double seconds;
    RenderStats stats;
};

}  // namespace

int main(int argc, char** argv) {
    fs::path work = fs::temp_directory_path() / "pyre-bench-render";
    int repeats = 5, size = 512;
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        if (a == "--work" && k + 1 < argc) work = argv[++k];
        else if (a == "--repeats" && k + 1 < argc) repeats = std::max(1, std::atoi(argv[++k]));
        else if (a == "--size" && k + 1 < argc) size = std::max(16, std::atoi(argv[++k]));
        else {
            std::fprintf(stderr, "usage: bench_render [--work DIR] [--repeats N] [--size W]\n");
            return 2;
        }
    }
    fs::create_directories(work);
    const int threads = omp_get_max_threads();
    std::printf("pyre render benchmark: %d thread(s), %dx%d, median of %d\n", threads, size, size, repeats);
    const std::string vdb = write_procedural_fire(work);
    std::printf("volume: %s (procedural fire, 64x128x64 voxels of 1/64 m, baked emission)\n\n", vdb.c_str());
    const double probe_rate = std::max(dense_probe_rate(), dense_probe_rate());

    // Camera: the default framing, which vdb_render gets as well.
    const GridMedium probe = load_medium(vdb, MediumOptions{});
    const Camera cam = default_camera(probe.bounds(), size, size, 40.0);
    const RenderSettings rs;

    // 1. rgb: wall time including load, render-only time and samples per second.
    RenderStats rgb_stats;
    const double rgb_wall = time_median(repeats, [&] {
        const GridMedium m = load_medium(vdb, MediumOptions{});
        render(m, cam, rs, &rgb_stats);
    });
    const double cpu0 = cpu_s();
    const double rgb_render = time_median(repeats, [&] { render(probe, cam, rs, &rgb_stats); });
    const double rgb_cpu = (cpu_s() - cpu0) / repeats;
    const double rgb_rate = double(rgb_stats.samples) / rgb_render;
    // A dense volume filling the frame: marching dominates (few misses, no skipping).
    const GridMedium dense = [] {
        DenseLattice L;
        L.nx = L.ny = L.nz = 128;
        L.channel_count = 4;
        L.voxel_size_m = 1.0 / 128;
        L.data.resize(std::size_t(128) * 128 * 128 * 4);
        for (std::size_t v = 0; v < L.data.size() / 4; ++v) {
            const float g = 0.5f + 0.4f * std::sin(0.01f * float(v % 9973));
            L.data[v * 4] = 0.5f * g;
            L.data[v * 4 + 1] = g;
            L.data[v * 4 + 2] = 0.5f * g;
            L.data[v * 4 + 3] = 0.2f * g;
        }
        return GridMedium::from_lattice(std::move(L), {"sigma_a", "emission.r", "emission.g", "emission.b"});
    }();
    const Camera dense_cam(Vec3(0.5, 0.5, 1.6), Vec3(0.5, 0.5, 0.5), Vec3(0, 1, 0), 45.0, size, size);
    RenderStats dense_stats;
    const double dense_render = time_median(repeats, [&] { render(dense, dense_cam, rs, &dense_stats); });
    const double dense_rate = double(dense_stats.samples) / dense_render;

    // 2. Threads: 1 vs all.
    omp_set_num_threads(1);
    const double one_thread = time_median(std::max(1, repeats / 2), [&] { render(probe, cam, rs); });
    omp_set_num_threads(threads);

    // 3. spectral-16 (band emission from temperature, 16 bands over 380–780 nm).
    MediumOptions so;
    so.mode = MediumMode::Spectral;
    so.bands.count = 16;
    const double first_load_start = now_s();
    const GridMedium spectral = load_medium(vdb, so);
    const double spec_first_load = now_s() - first_load_start;  // builds the band table
    RenderSettings ss = rs;
    const ColourPipeline pipeline = ColourPipeline::embedded_default();
    const RGBFromXYZ rgb_from_xyz = pipeline.rgb_from_xyz(pipeline.scene_linear_space(), blackbody_xyz(1700.0));
    ss.spectral_to_rgb = spectral_to_rgb_matrix(spectral.bands(), rgb_from_xyz);
    RenderStats spec_stats;
    const double spec_render = time_median(repeats, [&] { render(spectral, cam, ss, &spec_stats); });
    const double spec_wall = time_median(repeats, [&] {
        const GridMedium m = load_medium(vdb, so);
        render(m, cam, ss);
    });

    // 4. vdb_render on the same file (density only, its single-scattering shading),
    //    same camera position, look-at, resolution and threads; step ½ voxel like ours.
    const Vec3 e = cam.eye(), c = cam.look_at();
    char cmd[2048];
    const fs::path vdb_out = work / "vdb_render.exr";
    std::snprintf(cmd, sizeof cmd,
                  "vdb_render '%s' '%s' -name density -res %dx%d -translate %.6f,%.6f,%.6f "
                  "-lookat %.6f,%.6f,%.6f -fov 40 -step 0.5 -cpus %d >/dev/null 2>&1",
                  vdb.c_str(), vdb_out.c_str(), size, size, e.x, e.y, e.z, c.x, c.y, c.z, threads);
    double vdb_time = -1.0;
    if (std::system("command -v vdb_render >/dev/null 2>&1") == 0) {
        vdb_time = time_median(repeats, [&] {
            if (std::system(cmd) != 0) std::fprintf(stderr, "vdb_render failed: %s\n", cmd);
        });
    }

    std::printf("%-44s %10s %12s\n", "case", "median s", "ratio");
    std::printf("%-44s %10.3f %12s\n", "rgb render (load + render)", rgb_wall, "1.00");
    std::printf("%-44s %10.3f %12s\n", "rgb render only", rgb_render, "");
    std::printf("%-44s %10.1f M samples/s (%llu samples, %.1f per ray; %.1f M/s per CPU-second, "
                "x%d = %.1f M/s if the cores were ours)\n",
                "rgb rate", rgb_rate / 1e6, static_cast<unsigned long long>(rgb_stats.samples),
                double(rgb_stats.samples) / double(rgb_stats.rays), double(rgb_stats.samples) / rgb_cpu / 1e6,
                threads, threads * double(rgb_stats.samples) / rgb_cpu / 1e6);
    std::printf("%-44s %10.1f M samples/s (%.2fx the bare dense float4 probe: %.1f M/s)\n",
                "rgb rate, dense 128^3 volume filling the frame", dense_rate / 1e6, dense_rate / probe_rate,
                probe_rate / 1e6);
    std::printf("%-44s %10.3f %11.2fx speed-up 1->%d threads\n", "rgb render, 1 thread", one_thread,
                one_thread / rgb_render, threads);
    std::printf("%-44s %10.3f %11.2fx rgb render time\n", "spectral-16 render only", spec_render,
                spec_render / rgb_render);
    std::printf("%-44s %10.3f %11.2fx rgb wall (band table cached; first load %.2f s)\n",
                "spectral-16 (load + render)", spec_wall, spec_wall / rgb_wall, spec_first_load);
    std::printf("%-44s %10.1f M samples/s\n", "spectral-16 rate", double(spec_stats.samples) / spec_render / 1e6);
    if (vdb_time >= 0.0)
        std::printf("%-44s %10.3f %11.2fx pyre rgb wall (pyre is %.2fx faster)\n",
                    "vdb_render (load + render, density only)", vdb_time, vdb_time / rgb_wall,
                    vdb_time / rgb_wall);
    else
        std::printf("vdb_render not found: skipped\n");

    // 5. Walls: time and error of each method against `exact`, on the same scene.
    const int wsize = std::max(16, size / 2);
    const Camera wcam = default_camera(probe.bounds(), wsize, wsize, 40.0);
    {
        WallSettings probe_walls;
        probe_walls.method = WallMethod::Exact;
        std::printf("\nwalls (%dx%d, %zu emitting voxels, side walls and floor, albedo 0.5; error of the wall "
                    "light over pixels > 1 %% of its peak, vs exact):\n",
                    wsize, wsize, WallLighting(probe, probe_walls).emitter_count());
    }
    std::printf("%-12s %10s %14s %14s\n", "method", "seconds", "mean rel err", "max rel err");
    Image exact_img;
    const Image no_walls = render(probe, wcam, rs);
    for (WallMethod method : {WallMethod::Exact, WallMethod::MeanPoint, WallMethod::Tree}) {
        RenderSettings ws = rs;
        ws.walls.method = method;
        Image img;
        const int reps = method == WallMethod::Exact ? 1 : repeats;
        const double t = time_median(reps, [&] { img = render(probe, wcam, ws); });
        if (method == WallMethod::Exact) exact_img = img;
        // Errors of the wall light alone (image with walls minus image without),
        // against exact, over pixels where it exceeds 1 % of its peak.
        double sum = 0.0, worst = 0.0;
        long n = 0;
        if (method != WallMethod::Exact) {
            double peak = 0.0;
            for (std::size_t k = 0; k < img.pixels.size(); ++k)
                peak = std::max(peak, double(exact_img.pixels[k]) - double(no_walls.pixels[k]));
            for (std::size_t k = 0; k < img.pixels.size(); ++k) {
                const double ref = double(exact_img.pixels[k]) - double(no_walls.pixels[k]);
                if (ref < 1e-2 * peak) continue;
                const double err = std::abs(double(img.pixels[k]) - double(no_walls.pixels[k]) - ref) / ref;
                sum += err;
                worst = std::max(worst, err);
                ++n;
            }
        }
        std::printf("%-12s %10.3f %13.4f%% %13.4f%%\n", name_of(kWallMethodNames, method), t,
                    n ? 100.0 * sum / n : 0.0, 100.0 * worst);
    }
    return 0;
}
