// Bake benchmark: throughput in active voxels/s of the in-memory bake on a 256³ fog
// volume with 1 and 2 threads, and end-to-end file bake (read + bake + write) against
// reading the same input and writing the same output grids without computing them,
// with the same writer and compression, measured in the same run. Medians of N runs.
//
// Usage: bench_bake [--size N] [--runs R] [--work DIR] [--bands B] [--memory-only]
#include "pyre/colour/colour_pipeline.hpp"
#include "pyre/bake/emission_baker.hpp"
#include "pyre/openvdb/grid_io.hpp"

#include <openvdb/tools/Dense.h>
#include <omp.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace pyre;

namespace {

double seconds(const std::function<void()>& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// CPU seconds of the whole process (all threads): robust to other load on the machine.
double cpu_seconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// A 256³ fog volume: every voxel active, temperatures 600–2400 K, density 0–1.
struct Volume {
    openvdb::FloatGrid::Ptr temperature, density;
};

Volume make_volume(int n) {
    initialize_vdb();
    const openvdb::CoordBBox box(openvdb::Coord(0), openvdb::Coord(n - 1));
    openvdb::tools::Dense<float, openvdb::tools::LayoutZYX> T(box, 0.0f), rho(box, 0.0f);
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            for (int k = 0; k < n; ++k) {
                const double x = double(i) / n, y = double(j) / n, z = double(k) / n;
                const double s = std::sin(7.0 * x + 3.0 * y) * std::cos(5.0 * z - 2.0 * y);
                T.setValue(i, j, k, static_cast<float>(1500.0 + 900.0 * s));
                rho.setValue(i, j, k, static_cast<float>(0.5 + 0.49 * std::sin(11.0 * x * z + 4.0 * y)));
            }
    Volume v;
    v.temperature = openvdb::FloatGrid::create(0.0f);
    v.density = openvdb::FloatGrid::create(0.0f);
    // Tolerance −1: every voxel differs from it, so all are active (a full fog volume).
    openvdb::tools::copyFromDense(T, v.temperature->tree(), -1.0f);
    openvdb::tools::copyFromDense(rho, v.density->tree(), -1.0f);
    v.temperature->setName("temperature");
    v.density->setName("density");
    v.density->setGridClass(openvdb::GRID_FOG_VOLUME);
    for (auto& g : {v.temperature, v.density})
        g->setTransform(openvdb::math::Transform::createLinearTransform(1.0 / n));
    return v;
}

}  // namespace

int main(int argc, char** argv) {
    int n = 256, runs = 5, bands = 0;
    bool files = true;
    std::string work = (fs::temp_directory_path() / "pyre-bench-bake").string();
    for (int i = 1; i < argc; ++i) {
        const auto arg = [&](const char* name) { return std::strcmp(argv[i], name) == 0 && i + 1 < argc; };
        if (arg("--size")) n = std::atoi(argv[++i]);
        else if (arg("--runs")) runs = std::atoi(argv[++i]);
        else if (arg("--work")) work = argv[++i];
        else if (arg("--bands")) bands = std::atoi(argv[++i]);
        else if (std::strcmp(argv[i], "--memory-only") == 0) files = false;
        else {
            std::fprintf(stderr, "usage: bench_bake [--size N] [--runs R] [--work DIR] [--bands B] [--memory-only]\n");
            return 2;
        }
    }
    fs::create_directories(work);
    const int max_threads = omp_get_max_threads();
    std::printf("bench_bake: %d^3 fog volume, %d runs (median), %d bands, up to %d threads\n", n, runs,
                bands, max_threads);

    const Volume vol = make_volume(n);
    const double voxels = double(vol.temperature->activeVoxelCount());
    const ColourPipeline pipeline = ColourPipeline::embedded_default();
    BakeSettings settings;
    settings.bands = bands;
    settings.adaptation = Adaptation::parse("1800");
    const EmissionBaker baker(pipeline, settings, 1800.0);
    (void)baker.bake(*vol.temperature, vol.density.get(), 1.0);  // warm up (tables, pages)

    // 1. In memory, 1 and 2 threads.
    std::printf("\nin-memory bake (temperature + density -> emission%s)\n", bands ? " + bands" : "");
    double mvox_1 = 0.0;
    for (int threads : {1, 2}) {
        if (threads > max_threads) break;
        omp_set_num_threads(threads);
        // OpenVDB's own parallel steps (topology copy) run on TBB: hold it to the same count.
        const tbb::global_control tbb_threads(tbb::global_control::max_allowed_parallelism,
                                              static_cast<size_t>(threads));
        std::vector<double> t, cpu;
        for (int r = 0; r < runs; ++r) {
            const double c0 = cpu_seconds();
            t.push_back(seconds([&] { (void)baker.bake(*vol.temperature, vol.density.get(), 1.0); }));
            cpu.push_back(cpu_seconds() - c0);
        }
        const double m = median(t), best = *std::min_element(t.begin(), t.end());
        const double mvox = voxels / m / 1e6;
        if (threads == 1) mvox_1 = mvox;
        std::printf("  %d thread%s: %.3f s median (%.1f M active voxels/s), best %.3f s (%.1f M/s), "
                    "%.1f M voxels per CPU-second%s\n",
                    threads, threads > 1 ? "s" : " ", m, mvox, best, voxels / best / 1e6,
                    voxels / median(cpu) / 1e6,
                    threads > 1 ? (", " + std::to_string(mvox / mvox_1).substr(0, 4) + "x 1 thread").c_str() : "");
    }
    omp_set_num_threads(max_threads);
    if (!files) return 0;

    // 2. End to end vs plain read + write of the same grids, same writer (write_vdb_atomic,
    //    OpenVDB's default compression).
    const std::string in_path = work + "/in.vdb", out_path = work + "/out.vdb", copy_path = work + "/copy.vdb";
    write_vdb_atomic(in_path, {vol.temperature, vol.density}, openvdb::MetaMap());
    const BakedEmission baked = baker.bake(*vol.temperature, vol.density.get(), 1.0);
    std::vector<double> e2e, plain;
    // The peer reads with OpenVDB's io::File (VdbReadOptions::through_openvdb); the bake
    // reads through pyre's decoder, which checks every block and builds the trees.
    VdbReadOptions openvdb_alone;
    openvdb_alone.through_openvdb = true;
    for (int r = 0; r < runs; ++r) {
        // Alternate the two so drifting machine load hits both alike.
        plain.push_back(seconds([&] {
            const VdbFile f = read_vdb(in_path, openvdb_alone);
            openvdb::GridCPtrVec grids(f.grids.begin(), f.grids.end());
            grids.push_back(baked.emission);
            for (const auto& b : baked.bands) grids.push_back(b);
            write_vdb_atomic(copy_path, grids, *f.metadata);
        }));
        e2e.push_back(seconds([&] {
            const VdbFile f = read_vdb(in_path);
            const auto t = require_float_grid(f, "temperature");
            const auto d = require_float_grid(f, "density");
            const BakedEmission b = baker.bake(*t, d.get(), 1.0);
            openvdb::GridCPtrVec grids(f.grids.begin(), f.grids.end());
            grids.push_back(b.emission);
            for (const auto& g : b.bands) grids.push_back(g);
            openvdb::MetaMap meta = *f.metadata;
            baker.annotate(meta);
            write_vdb_atomic(out_path, grids, meta);
        }));
    }
    const double me = median(e2e), mp = median(plain);
    std::printf("\nend to end, %d threads (%.0f MB output)\n", max_threads, double(fs::file_size(out_path)) / 1e6);
    std::printf("  read + write only (peer): %.3f s median\n", mp);
    std::printf("  read + bake + write:      %.3f s median\n", me);
    std::printf("  ratio bake / peer:        %.3f (target <= 1.5)\n", me / mp);
    fs::remove(in_path);
    fs::remove(out_path);
    fs::remove(copy_path);
    return 0;
}
