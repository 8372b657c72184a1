// Micro-benchmark behind the sparse layout's choice (docs/render.md, "Layouts"):
// trilinear sampling cost of a dense interleaved 4-channel array versus NanoVDB
// (libnanovdb-dev 10.0.1, header-only, NanoVDB ABI 32.4.2) and pyre's own two
// layouts (its DenseCorners and SparseCorners with its trilinear kernel), all in the
// same simple emission-absorption march, same rays, same checksums.
//
// Run: scripts/bench.sh nanovdb [N=256] [W=256] [H=256] [repeats=5]
//
// Representations:
//   dense4    : std::vector<float>, 4 floats per voxel interleaved {sigma_a, er, eg, eb}, x fastest
//   nanoV4    : NanoVDB grid of nanovdb::Vec4f, built by nanovdb::GridBuilder<Vec4f>
//   nano4xF   : four NanoVDB float grids (one per channel), 4 accessors + 4 samplers
//   nanoV4c   : as nanoV4 but SampleFromVoxels<...,1,true> (stencil-caching trilinear; extra)
//   denseS    : dense float array of sigma_a only   (per-channel cost reference)
//   nanoS     : NanoVDB float grid of sigma_a only  (per-channel cost reference)

#include <nanovdb/NanoVDB.h>
#include <nanovdb/util/GridBuilder.h>
#include <nanovdb/util/GridHandle.h>
#include <nanovdb/util/HostBuffer.h>
#include <nanovdb/util/SampleFromVoxels.h>

#include "medium/trilinear.hpp"
#include "pyre/medium/grid_medium.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

using nanovdb::Coord;
using nanovdb::CoordBBox;
using nanovdb::Vec3f;
using nanovdb::Vec4f;

struct Cfg {
    int N = 256, W = 256, H = 256, reps = 5;
    float step = 0.5f;
    float dir[3];
};

struct Result {
    double sumL = 0, sumT = 0; // checksum: sum over rays of (Lr+Lg+Lb) and of final T
    uint64_t samples = 0;
};

// ---------------------------------------------------------------- ray set-up
// Parallel rays: origin on the z=0 plane, slightly shifted so the tilted rays cover the box.
// Returns false if the ray misses the box [0, N-1]^3 (index space, voxel centres at integers).
static inline bool rayBox(const Cfg& c, int px, int py, float o[3], float& t0, float& t1)
{
    const float N = float(c.N);
    o[0] = (px + 0.5f) * N / c.W - 0.05f * N;
    o[1] = (py + 0.5f) * N / c.H - 0.025f * N;
    o[2] = -1.0f;
    t0 = 0.0f;
    t1 = 1e30f;
    const float lo = 0.0f, hi = N - 1.0f;
    for (int a = 0; a < 3; ++a) {
        const float inv = 1.0f / c.dir[a];
        float ta = (lo - o[a]) * inv, tb = (hi - o[a]) * inv;
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
    }
    return t0 < t1;
}

// Generic marcher: `Sampler` is a per-ray object created by `makeSampler()` that returns
// sigma and emission (r,g,b) at index-space position q.
template<int NCH, typename MakeSampler>
static Result march(const Cfg& c, MakeSampler makeSampler)
{
    double sumL = 0, sumT = 0;
    uint64_t samples = 0;
    const float dx = c.step;
#pragma omp parallel for schedule(dynamic, 2) reduction(+ : sumL, sumT, samples)
    for (int py = 0; py < c.H; ++py) {
        for (int px = 0; px < c.W; ++px) {
            float o[3], t0, t1;
            if (!rayBox(c, px, py, o, t0, t1)) continue;
            auto smp = makeSampler(); // accessor + sampler created once per ray
            float T = 1.0f, Lr = 0, Lg = 0, Lb = 0;
            uint64_t ns = 0;
            for (float t = t0 + 0.5f * dx; t < t1; t += dx, ++ns) {
                const float q[3] = {o[0] + t * c.dir[0], o[1] + t * c.dir[1], o[2] + t * c.dir[2]};
                float v[4];
                smp(q, v);
                T *= std::exp(-v[0] * dx);
                if (NCH == 4) {
                    Lr += T * v[1] * dx;
                    Lg += T * v[2] * dx;
                    Lb += T * v[3] * dx;
                } else {
                    Lr += T * dx; // sigma-only: accumulate something dependent on T
                }
            }
            sumL += double(Lr) + double(Lg) + double(Lb);
            sumT += double(T);
            samples += ns;
        }
    }
    return Result{sumL, sumT, samples};
}

// ---------------------------------------------------------------- dense trilinear
// The clamped corners and weights of index-space q in an N³ array.
struct DenseCorners {
    int x0, x1, y0, y1, z0, z1;
    float ux, uy, uz;
    DenseCorners(const float q[3], int N)
    {
        const float fx = std::floor(q[0]), fy = std::floor(q[1]), fz = std::floor(q[2]);
        ux = q[0] - fx;
        uy = q[1] - fy;
        uz = q[2] - fz;
        x0 = std::min(std::max(int(fx), 0), N - 1), x1 = std::min(x0 + 1, N - 1);
        y0 = std::min(std::max(int(fy), 0), N - 1), y1 = std::min(y0 + 1, N - 1);
        z0 = std::min(std::max(int(fz), 0), N - 1), z1 = std::min(z0 + 1, N - 1);
    }
};

// C interleaved channels per voxel (4: sigma_a and RGB; 1: sigma_a alone).
template <int C>
struct DenseSampler {
    const float* d;
    int N;
    void operator()(const float q[3], float out[4]) const
    {
        const DenseCorners k(q, N);
        const size_t sN = size_t(N);
        auto idx = [&](int x, int y, int z) { return C * (size_t(x) + sN * (size_t(y) + sN * size_t(z))); };
        const float* p000 = d + idx(k.x0, k.y0, k.z0); const float* p100 = d + idx(k.x1, k.y0, k.z0);
        const float* p010 = d + idx(k.x0, k.y1, k.z0); const float* p110 = d + idx(k.x1, k.y1, k.z0);
        const float* p001 = d + idx(k.x0, k.y0, k.z1); const float* p101 = d + idx(k.x1, k.y0, k.z1);
        const float* p011 = d + idx(k.x0, k.y1, k.z1); const float* p111 = d + idx(k.x1, k.y1, k.z1);
        for (int ch = 0; ch < C; ++ch) {
            const float a00 = p000[ch] + k.ux * (p100[ch] - p000[ch]);
            const float a10 = p010[ch] + k.ux * (p110[ch] - p010[ch]);
            const float a01 = p001[ch] + k.ux * (p101[ch] - p001[ch]);
            const float a11 = p011[ch] + k.ux * (p111[ch] - p011[ch]);
            const float b0 = a00 + k.uy * (a10 - a00);
            const float b1 = a01 + k.uy * (a11 - a01);
            out[ch] = b0 + k.uz * (b1 - b0);
        }
    }
};

// pyre's kernels: the corners of its dense lattice or of its sparse bricks, then its
// trilinear interpolation (the march's own code).
struct PyreDenseSampler {
    pyre::detail::DenseCorners corners;
    void operator()(const float q[3], float out[4]) const
    {
        pyre::detail::trilinear_from<4>(corners(q[0], q[1], q[2]), 4, out);
    }
};
struct PyreSparseSampler {
    mutable pyre::detail::SparseCorners corners;  // remembers its last brick
    void operator()(const float q[3], float out[4]) const
    {
        pyre::detail::trilinear_from<4>(corners(q[0], q[1], q[2]), 4, out);
    }
};

// ---------------------------------------------------------------- NanoVDB samplers
// ReadAccessor<BuildT,0,1,2> (== nanovdb::DefaultReadAccessor<BuildT>, what grid.getAccessor() returns)
// SampleFromVoxels<AccT, 1, false> = trilinear, no stencil cache. It stores a *reference* to the
// accessor, so the accessor must outlive the sampler -> keep both in one struct (non-copyable use).
template<typename BuildT>
using NanoAcc = nanovdb::ReadAccessor<BuildT, 0, 1, 2>;
template<typename BuildT>
using NanoTri = nanovdb::SampleFromVoxels<NanoAcc<BuildT>, 1, false>;

struct NanoSamplerV4 {
    NanoAcc<Vec4f> acc;
    NanoTri<Vec4f> smp;
    explicit NanoSamplerV4(const nanovdb::NanoGrid<Vec4f>* g) : acc(g->getAccessor()), smp(acc) {}
    NanoSamplerV4(const NanoSamplerV4& o) : acc(o.acc), smp(acc) {} // rebind reference on copy
    void operator()(const float q[3], float out[4]) const
    {
        const Vec4f v = smp(Vec3f(q[0], q[1], q[2]));
        out[0] = v[0]; out[1] = v[1]; out[2] = v[2]; out[3] = v[3];
    }
};

// Same, but the caching trilinear specialisation SampleFromVoxels<AccT,1,true> (re-uses the 2x2x2
// stencil while consecutive samples stay in the same cell) -- extra, for information.
struct NanoSamplerV4Cached {
    NanoAcc<Vec4f> acc;
    nanovdb::SampleFromVoxels<NanoAcc<Vec4f>, 1, true> smp;
    explicit NanoSamplerV4Cached(const nanovdb::NanoGrid<Vec4f>* g) : acc(g->getAccessor()), smp(acc) {}
    NanoSamplerV4Cached(const NanoSamplerV4Cached& o) : acc(o.acc), smp(acc) {}
    void operator()(const float q[3], float out[4]) const
    {
        const Vec4f v = smp(Vec3f(q[0], q[1], q[2]));
        out[0] = v[0]; out[1] = v[1]; out[2] = v[2]; out[3] = v[3];
    }
};

struct NanoSamplerF1 {
    NanoAcc<float> acc;
    NanoTri<float> smp;
    explicit NanoSamplerF1(const nanovdb::NanoGrid<float>* g) : acc(g->getAccessor()), smp(acc) {}
    NanoSamplerF1(const NanoSamplerF1& o) : acc(o.acc), smp(acc) {}
    void operator()(const float q[3], float out[4]) const { out[0] = smp(Vec3f(q[0], q[1], q[2])); }
};

struct NanoSampler4xF {
    NanoSamplerF1 s0, s1, s2, s3;
    NanoSampler4xF(const nanovdb::NanoGrid<float>* const g[4]) : s0(g[0]), s1(g[1]), s2(g[2]), s3(g[3]) {}
    void operator()(const float q[3], float out[4]) const
    {
        const Vec3f p(q[0], q[1], q[2]);
        out[0] = s0.smp(p); out[1] = s1.smp(p); out[2] = s2.smp(p); out[3] = s3.smp(p);
    }
};

// ---------------------------------------------------------------- timing
static double timeOnce(const std::function<Result()>& f, Result& r)
{
    auto t0 = std::chrono::steady_clock::now();
    r = f();
    auto t1 = std::chrono::steady_clock::now();
    return std::chrono::duration<double>(t1 - t0).count();
}

static double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

int main(int argc, char** argv)
{
    Cfg c;
    if (argc > 1) c.N = std::atoi(argv[1]);
    if (argc > 2) c.W = std::atoi(argv[2]);
    if (argc > 3) c.H = std::atoi(argv[3]);
    if (argc > 4) c.reps = std::atoi(argv[4]);
    {
        const float d[3] = {0.1f, 0.05f, 1.0f};
        const float l = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        for (int a = 0; a < 3; ++a) c.dir[a] = d[a] / l;
    }
    const int N = c.N;
    std::printf("NanoVDB ABI %d.%d.%d | N=%d image=%dx%d step=%.2f reps=%d omp_max_threads=%d\n",
                NANOVDB_MAJOR_VERSION_NUMBER, NANOVDB_MINOR_VERSION_NUMBER, NANOVDB_PATCH_VERSION_NUMBER,
                N, c.W, c.H, c.step, c.reps, omp_get_max_threads());

    // ---- 1. procedural volume, dense interleaved (x fastest)
    const size_t nvox = size_t(N) * N * N;
    std::vector<float> dense4(4 * nvox), denseS(nvox);
    const float cx = 0.5f * (N - 1), R = 0.45f * N, s = 0.2f * N;
    size_t nonzero = 0;
#pragma omp parallel for reduction(+ : nonzero)
    for (int z = 0; z < N; ++z)
        for (int y = 0; y < N; ++y)
            for (int x = 0; x < N; ++x) {
                const float X = x - cx, Y = y - cx, Z = z - cx;
                const float r2 = X * X + Y * Y + Z * Z;
                float v[4] = {0, 0, 0, 0};
                if (r2 < R * R) {
                    const float g = std::exp(-r2 / (2 * s * s));
                    v[0] = 20.0f * g / N; // sigma_a per voxel length (optical depth ~ O(10) through the blob)
                    v[1] = 1.0f + 0.5f * std::sin(0.05f * x);
                    v[2] = g * (1.0f + 0.5f * std::cos(0.07f * y));
                    v[3] = 0.5f + 0.5f * float(z) / N;
                }
                const size_t i = size_t(x) + size_t(N) * (size_t(y) + size_t(N) * z);
                for (int ch = 0; ch < 4; ++ch) dense4[4 * i + ch] = v[ch];
                denseS[i] = v[0];
                nonzero += (v[0] != 0 || v[1] != 0 || v[2] != 0 || v[3] != 0);
            }

    // ---- 2. NanoVDB grids via nanovdb::GridBuilder (no OpenVDB)
    const CoordBBox bbox(Coord(0), Coord(N - 1));
    auto tb = std::chrono::steady_clock::now();
    nanovdb::GridBuilder<Vec4f> bV4(Vec4f(0.0f)); // background 0 -> zero voxels stay inactive/unset
    bV4([&](const Coord& ijk) -> Vec4f {
            const float* p = &dense4[4 * (size_t(ijk[0]) + size_t(N) * (size_t(ijk[1]) + size_t(N) * ijk[2]))];
            return Vec4f(p[0], p[1], p[2], p[3]);
        }, bbox);
    nanovdb::GridHandle<nanovdb::HostBuffer> hV4 = bV4.getHandle(1.0, nanovdb::Vec3d(0.0), "vol4");
    auto te = std::chrono::steady_clock::now();
    const auto* gV4 = hV4.grid<Vec4f>();
    if (!gV4) { std::fprintf(stderr, "Vec4f grid is null\n"); return 1; }
    std::printf("build Vec4f grid: %.2f s, type=%s, active=%llu (dense nonzero=%zu)\n",
                std::chrono::duration<double>(te - tb).count(), nanovdb::toStr(gV4->gridType()),
                (unsigned long long)gV4->activeVoxelCount(), nonzero);

    // four float grids; channel 0 doubles as the sigma-only grid
    nanovdb::GridHandle<nanovdb::HostBuffer> hF[4];
    const nanovdb::NanoGrid<float>* gF[4];
    for (int ch = 0; ch < 4; ++ch) {
        nanovdb::GridBuilder<float> bF(0.0f);
        bF([&](const Coord& ijk) -> float {
               return dense4[4 * (size_t(ijk[0]) + size_t(N) * (size_t(ijk[1]) + size_t(N) * ijk[2])) + ch];
           }, bbox);
        hF[ch] = bF.getHandle(1.0, nanovdb::Vec3d(0.0), "ch" + std::to_string(ch));
        gF[ch] = hF[ch].grid<float>();
        if (!gF[ch]) { std::fprintf(stderr, "float grid null\n"); return 1; }
    }

    std::printf("memory: dense4 = %.2f MiB, nanoV4 = %.2f MiB, nano4xF = %.2f MiB (%.2f+%.2f+%.2f+%.2f), "
                "denseS = %.2f MiB, nanoS = %.2f MiB\n",
                dense4.size() * 4 / 1048576.0, hV4.size() / 1048576.0,
                (hF[0].size() + hF[1].size() + hF[2].size() + hF[3].size()) / 1048576.0,
                hF[0].size() / 1048576.0, hF[1].size() / 1048576.0, hF[2].size() / 1048576.0,
                hF[3].size() / 1048576.0, denseS.size() * 4 / 1048576.0, hF[0].size() / 1048576.0);

    // ---- pyre's layouts of the same voxels
    pyre::DenseLattice lattice;
    lattice.nx = lattice.ny = lattice.nz = N;
    lattice.channel_count = 4;
    lattice.voxel_size_m = 1.0;
    lattice.data.assign(dense4.begin(), dense4.end());
    const pyre::GridMedium pyre_dense =
        pyre::GridMedium::from_lattice(lattice, {"sigma_a", "emission.r", "emission.g", "emission.b"});
    const pyre::GridMedium pyre_sparse = pyre::GridMedium::from_lattice(
        lattice, {"sigma_a", "emission.r", "emission.g", "emission.b"}, "", pyre::MediumLayout::Sparse);
    std::printf("memory: pyre dense = %.2f MiB, pyre sparse = %.2f MiB\n", pyre_dense.stored_bytes() / 1048576.0,
                pyre_sparse.stored_bytes() / 1048576.0);

    // ---- 3./4. march & time
    struct Method {
        const char* name;
        std::function<Result()> run;
    };
    const float* d4 = dense4.data();
    const float* dS = denseS.data();
    std::vector<Method> methods = {
        {"dense4", [&] { return march<4>(c, [&] { return DenseSampler<4>{d4, N}; }); }},
        {"nanoV4", [&] { return march<4>(c, [&] { return NanoSamplerV4(gV4); }); }},
        {"nano4xF", [&] { return march<4>(c, [&] { return NanoSampler4xF(gF); }); }},
        {"nanoV4c", [&] { return march<4>(c, [&] { return NanoSamplerV4Cached(gV4); }); }},
        {"denseS", [&] { return march<1>(c, [&] { return DenseSampler<1>{dS, N}; }); }},
        {"nanoS", [&] { return march<1>(c, [&] { return NanoSamplerF1(gF[0]); }); }},
        {"pyreD", [&] { return march<4>(c, [&] { return PyreDenseSampler{pyre::detail::DenseCorners(pyre_dense.lattice())}; }); }},
        {"pyreS", [&] {
             return march<4>(c, [&] { return PyreSparseSampler{pyre::detail::SparseCorners(*pyre_sparse.sparse_lattice())}; });
         }},
    };

    const int threadCounts[2] = {1, 2};
    std::vector<std::vector<double>> msps(methods.size(), std::vector<double>(2));
    std::vector<Result> res(methods.size());
    for (int ti = 0; ti < 2; ++ti) {
        omp_set_num_threads(threadCounts[ti]);
        for (size_t m = 0; m < methods.size(); ++m) {
            Result r;
            timeOnce(methods[m].run, r); // warm-up
            std::vector<double> ts;
            for (int k = 0; k < c.reps; ++k) ts.push_back(timeOnce(methods[m].run, r));
            const double tm = median(ts);
            msps[m][ti] = r.samples / tm / 1e6;
            res[m] = r;
            std::printf("threads=%d %-8s median %.4f s (min %.4f max %.4f)  samples=%llu  %.1f Msamples/s  "
                        "sumL=%.9e sumT=%.9e\n",
                        threadCounts[ti], methods[m].name, tm, *std::min_element(ts.begin(), ts.end()),
                        *std::max_element(ts.begin(), ts.end()), (unsigned long long)r.samples, msps[m][ti],
                        r.sumL, r.sumT);
            std::fflush(stdout);
        }
    }

    // ---- checksum agreement
    auto rel = [](double a, double b) { return std::fabs(a - b) / std::max(std::fabs(a), 1e-300); };
    bool ok = true;
    auto check = [&](size_t a, size_t b) {
        const double eL = rel(res[a].sumL, res[b].sumL), eT = rel(res[a].sumT, res[b].sumT);
        const bool pass = eL < 1e-5 && eT < 1e-5 && res[a].samples == res[b].samples;
        ok = ok && pass;
        std::printf("check %s vs %s: rel diff sumL=%.2e sumT=%.2e -> %s\n", methods[a].name, methods[b].name, eL,
                    eT, pass ? "OK" : "FAIL");
    };
    check(0, 1);
    check(0, 2);
    check(0, 3);
    check(4, 5);
    check(0, 6);
    check(0, 7);

    std::printf("\nSUMMARY N=%d (Msamples/s; ratio = nano/dense)\n", N);
    std::printf("%-8s %10s %10s\n", "method", "1 thread", "2 threads");
    for (size_t m = 0; m < methods.size(); ++m)
        std::printf("%-8s %10.1f %10.1f\n", methods[m].name, msps[m][0], msps[m][1]);
    std::printf("ratio nanoV4/dense4   %6.3f %6.3f\n", msps[1][0] / msps[0][0], msps[1][1] / msps[0][1]);
    std::printf("ratio nano4xF/dense4  %6.3f %6.3f\n", msps[2][0] / msps[0][0], msps[2][1] / msps[0][1]);
    std::printf("ratio nanoV4c/dense4  %6.3f %6.3f\n", msps[3][0] / msps[0][0], msps[3][1] / msps[0][1]);
    std::printf("ratio nanoS/denseS    %6.3f %6.3f\n", msps[5][0] / msps[4][0], msps[5][1] / msps[4][1]);
    std::printf("ratio pyreD/dense4    %6.3f %6.3f\n", msps[6][0] / msps[0][0], msps[6][1] / msps[0][1]);
    std::printf("ratio pyreS/pyreD     %6.3f %6.3f\n", msps[7][0] / msps[6][0], msps[7][1] / msps[6][1]);
    std::printf("ratio nanoV4/pyreS    %6.3f %6.3f\n", msps[1][0] / msps[7][0], msps[1][1] / msps[7][1]);
    std::printf("ratio nanoV4c/pyreS   %6.3f %6.3f\n", msps[3][0] / msps[7][0], msps[3][1] / msps[7][1]);
    return ok ? 0 : 2;
}
