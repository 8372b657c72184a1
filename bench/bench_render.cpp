// Render benchmark (README "Render benchmark"): samples per second in rgb and
// spectral-16 modes, the 1 → 2 thread speed-up, the default-scene-sized fire at
// 512×512 against `vdb_render` (OpenVDB tools, density only) in the same run, wall
// time including loading, and the wall methods' time and error against `exact`; then
// the sparse layout (docs/render.md, "Layouts"): its samples per second on the dense
// cases, memory (peak RSS, VmHWM, each case in a process of its own) and time for one
// active set in growing boxes and for growing active fractions of one box, and a
// production-sized sparse volume at 1920×1080 beside `vdb_render`.
//
// usage: bench_render [--work DIR] [--repeats N] [--size W] [--fraction-box N]
//                     [--production WxHxD] [--no-production]
//        bench_render --measure FILE W H dense|sparse|auto   (one case; prints its figures)
#include "procedural/procedural_fire.hpp"
#include "pyre/colour/colour_pipeline.hpp"
#include "pyre/bake/emission_baker.hpp"
#include "pyre/openvdb/grid_io.hpp"
#include "pyre/render/render.hpp"

#include <openvdb/openvdb.h>

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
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

// This process's peak resident memory (VmHWM), bytes.
double peak_rss_bytes() {
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line))
        if (line.rfind("VmHWM:", 0) == 0) return 1024.0 * std::atof(line.c_str() + 6);
    return 0.0;
}

// One case in a process of its own (so that its VmHWM is its own): load FILE in the
// layout named, render W×H from the default camera, print the figures on one line.
int measure(const std::string& file, int w, int h, const std::string& layout) {
    MediumOptions o;
    o.layout = layout == "dense" ? MediumLayout::Dense : layout == "sparse" ? MediumLayout::Sparse : MediumLayout::Auto;
    const double t0 = now_s();
    const GridMedium m = load_medium(file, o);
    const double t1 = now_s();
    const Camera cam = default_camera(m.bounds(), w, h, 40.0);
    RenderStats stats;
    render(m, cam, RenderSettings{}, &stats);
    const double t2 = now_s();
    std::printf("%.6f %.6f %llu %.0f %llu %s %d %d %d\n", t1 - t0, t2 - t1, static_cast<unsigned long long>(stats.samples),
                peak_rss_bytes(), static_cast<unsigned long long>(m.stored_bytes()), name_of(kMediumLayoutNames, m.layout()),
                m.lattice().nx, m.lattice().ny, m.lattice().nz);
    return 0;
}

struct Measured {
    double load_s = 0, render_s = 0, samples = 0, peak_bytes = 0, stored_bytes = 0;
    std::string layout;
    int n[3] = {0, 0, 0};
};

// `self --measure …` as a child process; the median of `repeats` runs by render time.
Measured measure_in_child(const std::string& self, const std::string& file, int w, int h, const std::string& layout,
                          int repeats) {
    std::vector<Measured> runs;
    for (int k = 0; k < repeats; ++k) {
        const std::string cmd = "'" + self + "' --measure '" + file + "' " + std::to_string(w) + " " +
                                std::to_string(h) + " " + layout;
        FILE* p = popen(cmd.c_str(), "r");
        Measured m;
        char name[32] = {0};
        if (!p || std::fscanf(p, "%lf %lf %lf %lf %lf %31s %d %d %d", &m.load_s, &m.render_s, &m.samples,
                              &m.peak_bytes, &m.stored_bytes, name, &m.n[0], &m.n[1], &m.n[2]) != 9) {
            std::fprintf(stderr, "bench_render: case failed: %s\n", cmd.c_str());
            if (p) pclose(p);
            std::exit(1);
        }
        pclose(p);
        m.layout = name;
        runs.push_back(m);
    }
    std::sort(runs.begin(), runs.end(), [](const Measured& a, const Measured& b) { return a.render_s < b.render_s; });
    return runs[runs.size() / 2];
}

// A sparse volume of balls (density and baked-looking emission, smooth inside each
// ball, zero outside), h = 1/256 m. Returns its active voxels, and the leaves and
// memory of the two grids' OpenVDB trees (what a renderer holding the trees holds).
struct Puff {
    int x, y, z, r;
};
struct Written {
    std::uint64_t active = 0, leaves = 0, tree_bytes = 0;
};
Written write_puffs(const std::string& path, const std::vector<Puff>& puffs, bool fill_box = false,
                          int box = 0) {
    auto density = openvdb::FloatGrid::create(0.0f);
    density->setName("density");
    auto emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    emission->setName("emission");
    const auto xf = openvdb::math::Transform::createLinearTransform(1.0 / 256.0);
    density->setTransform(xf);
    emission->setTransform(xf->copy());
    const auto value = [](double w, int x, int y, int z) {
        const float d = float(40.0 * w + 2.0 * (1.0 + std::sin(0.21 * x + 0.13 * y + 0.17 * z)));
        return std::pair<float, openvdb::Vec3s>(d, openvdb::Vec3s(float(300.0 * w * w), float(120.0 * w), float(20.0 * w)));
    };
    if (fill_box) {
        // Every voxel of the box active, leaf by leaf.
        density->tree().fill(openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(box - 1)), 0.0f, true);
        emission->tree().fill(openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(box - 1)), openvdb::Vec3s(0.0f), true);
        density->tree().voxelizeActiveTiles();
        emission->tree().voxelizeActiveTiles();
        for (auto leaf = density->tree().beginLeaf(); leaf; ++leaf)
            for (auto v = leaf->beginValueOn(); v; ++v) {
                const openvdb::Coord c = v.getCoord();
                const double w = 0.5 + 0.5 * std::sin(0.05 * c.x()) * std::cos(0.04 * c.y());
                v.setValue(value(w, c.x(), c.y(), c.z()).first);
            }
        for (auto leaf = emission->tree().beginLeaf(); leaf; ++leaf)
            for (auto v = leaf->beginValueOn(); v; ++v) {
                const openvdb::Coord c = v.getCoord();
                const double w = 0.5 + 0.5 * std::sin(0.05 * c.x()) * std::cos(0.04 * c.y());
                v.setValue(value(w, c.x(), c.y(), c.z()).second);
            }
    } else {
        auto d = density->getAccessor();
        auto e = emission->getAccessor();
        for (const Puff& p : puffs)
            for (int z = -p.r; z <= p.r; ++z)
                for (int y = -p.r; y <= p.r; ++y)
                    for (int x = -p.r; x <= p.r; ++x) {
                        const double w = 1.0 - double(x * x + y * y + z * z) / double(p.r * p.r);
                        if (w <= 0.0) continue;
                        const auto v = value(w, p.x + x, p.y + y, p.z + z);
                        d.setValue(openvdb::Coord(p.x + x, p.y + y, p.z + z), v.first);
                        e.setValue(openvdb::Coord(p.x + x, p.y + y, p.z + z), v.second);
                    }
    }
    openvdb::MetaMap meta;
    meta.insertMeta("pyre:sigma_a_per_density", openvdb::FloatMetadata(1.0f));
    write_vdb_atomic(path, {density, emission}, meta);
    return {density->activeVoxelCount(), density->tree().leafCount(),
            density->memUsage() + emission->memUsage()};
}

// Puffs of radius r on a jittered lattice over an nx × ny × nz box until about
// `fraction` of it is active (the procedural sparse fire of the production case).
std::vector<Puff> puffs_filling(int nx, int ny, int nz, double fraction, int r, unsigned seed) {
    std::mt19937 rng(seed);
    const double per = 4.18879 * r * r * r;  // 4/3 π r³
    const long count = std::max(1L, long(fraction * double(nx) * ny * nz / per));
    std::uniform_int_distribution<int> ux(r, nx - 1 - r), uy(r, ny - 1 - r), uz(r, nz - 1 - r);
    std::vector<Puff> puffs;
    for (long k = 0; k < count; ++k) puffs.push_back({ux(rng), uy(rng), uz(rng), r});
    return puffs;
}

// vdb_render's command line for the camera at `eye` looking at `look_at` (horizontal
// field of view 40°, step ½ voxel like pyre's), `threads` CPUs.
std::string fmt_vdb_render(const std::string& in, const std::string& out, const Vec3& eye, const Vec3& look_at,
                           int threads, int w = 1920, int h = 1080) {
    char cmd[2048];
    std::snprintf(cmd, sizeof cmd,
                  "vdb_render '%s' '%s' -name density -res %dx%d -translate %.6f,%.6f,%.6f "
                  "-lookat %.6f,%.6f,%.6f -fov 40 -step 0.5 -cpus %d",
                  in.c_str(), out.c_str(), w, h, eye.x, eye.y, eye.z, look_at.x, look_at.y, look_at.z, threads);
    return cmd;
}

}  // namespace

int main(int argc, char** argv) {
    fs::path work = fs::temp_directory_path() / "pyre-bench-render";
    int repeats = 5, size = 512, fraction_box = 512;
    int production[3] = {1024, 2048, 1024};
    bool run_production = true;
    if (argc == 6 && std::string(argv[1]) == "--measure") {
        initialize_vdb();
        return measure(argv[2], std::atoi(argv[3]), std::atoi(argv[4]), argv[5]);
    }
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        if (a == "--work" && k + 1 < argc) work = argv[++k];
        else if (a == "--repeats" && k + 1 < argc) repeats = std::max(1, std::atoi(argv[++k]));
        else if (a == "--size" && k + 1 < argc) size = std::max(16, std::atoi(argv[++k]));
        else if (a == "--fraction-box" && k + 1 < argc) fraction_box = std::max(64, std::atoi(argv[++k]));
        else if (a == "--production" && k + 1 < argc &&
                 std::sscanf(argv[++k], "%dx%dx%d", &production[0], &production[1], &production[2]) == 3) {
        } else if (a == "--no-production") run_production = false;
        else {
            std::fprintf(stderr, "usage: bench_render [--work DIR] [--repeats N] [--size W] [--fraction-box N] "
                                 "[--production WxHxD] [--no-production]\n");
            return 2;
        }
    }
    const std::string self = fs::canonical("/proc/self/exe").string();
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
    const fs::path vdb_out = work / "vdb_render.exr";
    const std::string cmd = fmt_vdb_render(vdb, vdb_out.string(), e, c, threads, size, size) + " >/dev/null 2>&1";
    double vdb_time = -1.0;
    if (std::system("command -v vdb_render >/dev/null 2>&1") == 0) {
        vdb_time = time_median(repeats, [&] {
            if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "vdb_render failed: %s\n", cmd.c_str());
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

    // 5. The sparse layout on the dense cases (MediumLayout::Sparse forces it).
    {
        MediumOptions sparse_options;
        sparse_options.layout = MediumLayout::Sparse;
        const GridMedium fire_sparse = load_medium(vdb, sparse_options);
        RenderStats st;
        const double fire_t = time_median(repeats, [&] { render(fire_sparse, cam, rs, &st); });
        const double fire_rate = double(st.samples) / fire_t;
        DenseLattice copy = dense.lattice();
        const GridMedium box_sparse = GridMedium::from_lattice(std::move(copy), dense.channel_names(), "",
                                                               MediumLayout::Sparse);
        RenderStats bst;
        const double box_t = time_median(repeats, [&] { render(box_sparse, dense_cam, rs, &bst); });
        const double box_rate = double(bst.samples) / box_t;
        std::printf("\nsparse layout on the dense cases (same images, bit for bit):\n");
        std::printf("%-44s %10.1f M samples/s (%.2fx dense: %.1f M/s)\n", "rgb rate, procedural fire, sparse",
                    fire_rate / 1e6, fire_rate / rgb_rate, rgb_rate / 1e6);
        std::printf("%-44s %10.1f M samples/s (%.2fx dense: %.1f M/s)\n", "rgb rate, dense 128^3 volume, sparse",
                    box_rate / 1e6, box_rate / dense_rate, dense_rate / 1e6);
    }

    // 6. Memory and time against the box and the active voxels, each case a process.
    const int msize = 256;
    std::printf("\nsparse scale curve (%dx%d, default camera; peak RSS = the process's VmHWM, median of 3):\n", msize,
                msize);
    std::printf("%-34s %12s %9s %9s %10s %11s %11s %11s %8s\n", "case", "active vox", "load s", "render s",
                "M samp/s", "peak MiB", "stored MiB", "VDB trees", "layout");
    const auto row = [&](const std::string& name, const Written& w, const Measured& m) {
        std::printf("%-34s %12llu %9.3f %9.3f %10.1f %11.1f %11.1f %11.1f %8s\n", name.c_str(),
                    static_cast<unsigned long long>(w.active), m.load_s, m.render_s, m.samples / m.render_s / 1e6,
                    m.peak_bytes / 1048576.0, m.stored_bytes / 1048576.0, w.tree_bytes / 1048576.0, m.layout.c_str());
    };
    std::vector<Measured> boxes;
    for (const int side : {256, 1024, 4096}) {
        const std::string file = (work / ("two_blobs_" + std::to_string(side) + ".vdb")).string();
        const Written active = write_puffs(file, {{16, 16, 16, 16}, {side - 17, side - 17, side - 17, 16}});
        boxes.push_back(measure_in_child(self, file, msize, msize, "auto", 3));
        row("two blobs, box " + std::to_string(side) + "^3", active, boxes.back());
    }
    std::printf("  peak memory 1024^3 / 256^3: %.2fx, 4096^3 / 256^3: %.2fx (flat: within 1.2x)\n",
                boxes[1].peak_bytes / boxes[0].peak_bytes, boxes[2].peak_bytes / boxes[0].peak_bytes);
    std::vector<std::pair<Written, Measured>> fractions;
    const int nb = fraction_box;
    for (const double f : {0.01, 0.10, 1.0}) {
        const std::string file = (work / ("fraction_" + std::to_string(int(100 * f)) + ".vdb")).string();
        const Written active =
            f < 1.0 ? write_puffs(file, puffs_filling(nb, nb, nb, f, 12, 7)) : write_puffs(file, {}, true, nb);
        fractions.push_back({active, measure_in_child(self, file, msize, msize, "sparse", 3)});
        char name[64];
        std::snprintf(name, sizeof name, "%.0f %% of %d^3 (requested)", 100 * f, nb);
        row(name, active, fractions.back().second);
    }
    {
        const auto& a = fractions[1];
        const auto& b = fractions[2];
        const double active_ratio = double(b.first.active) / double(a.first.active);
        std::printf("  10 %% -> 100 %%: active voxels x%.2f, leaves x%.2f, OpenVDB trees x%.2f; pyre: stored memory "
                    "x%.2f, peak memory x%.2f, load time x%.2f (proportional: within +-30 %% of the active ratio)\n",
                    active_ratio, double(b.first.leaves) / double(a.first.leaves),
                    double(b.first.tree_bytes) / double(a.first.tree_bytes), b.second.stored_bytes / a.second.stored_bytes,
                    b.second.peak_bytes / a.second.peak_bytes, b.second.load_s / a.second.load_s);
    }

    // 7. A production-sized sparse volume at 1920x1080 beside vdb_render (density only).
    if (run_production) {
        const int px = production[0], py = production[1], pz = production[2];
        const std::string file = (work / "production.vdb").string();
        const double tw = now_s();
        const Written active = write_puffs(file, puffs_filling(px, py, pz, 0.03, 24, 11));
        std::printf("\nproduction-sized volume: %dx%dx%d voxels, %llu active (%.1f %%), written in %.0f s\n", px, py,
                    pz, static_cast<unsigned long long>(active.active),
                    100.0 * double(active.active) / (double(px) * py * pz), now_s() - tw);
        const Measured m = measure_in_child(self, file, 1920, 1080, "auto", 1);
        row("pyre render 1920x1080", active, m);
        // vdb_render with the same camera (its own default framing differs).
        MediumOptions mo;
        mo.layout = MediumLayout::Sparse;
        const GridMedium pm = load_medium(file, mo);
        const Camera pc = default_camera(pm.bounds(), 1920, 1080, 40.0);
        const Vec3 pe = pc.eye(), pl = pc.look_at();
        const fs::path out = work / "production_vdb_render.exr";
        const std::string vcmd = fmt_vdb_render(file, out.string(), pe, pl, threads);
        if (std::system("command -v vdb_render >/dev/null 2>&1") == 0) {
            const std::string timed = "/usr/bin/time -f '%e %M' " + vcmd + " 2>&1 >/dev/null | tail -1";
            FILE* p = popen(timed.c_str(), "r");
            double secs = 0, kb = 0;
            if (p && std::fscanf(p, "%lf %lf", &secs, &kb) == 2)
                std::printf("%-34s %12s %9s %9.3f %10s %11.1f   (load + render; pyre is %.2fx faster, %.2fx the memory)\n",
                            "vdb_render 1920x1080", "", "", secs, "", kb / 1024.0, secs / (m.load_s + m.render_s),
                            m.peak_bytes / (kb * 1024.0));
            else
                std::printf("vdb_render failed: %s\n", vcmd.c_str());
            if (p) pclose(p);
        } else {
            std::printf("vdb_render not found: skipped\n");
        }
        fs::remove(file);
    }

    // 8. Walls: time and error of each method against `exact`, on the same scene.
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
