#include "sim/fire_solver.hpp"

#include "pyre/core/error.hpp"
#include "pyre/core/page_memory.hpp"
#include "sim/advection.hpp"
#include "sim/combustion.hpp"
#include "sim/forces.hpp"
#include "sim/ghost_fluid.hpp"
#include "sim/level_set.hpp"
#include "sim/mixing.hpp"
#include "sim/mac_grid.hpp"
#include "sim/pressure_solver.hpp"
#include "sim/sources.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <istream>
#include <optional>
#include <ostream>
#include <sstream>

namespace pyre::sim {

namespace {

constexpr int kMaxSubstepsPerFrame = 500;  // more means a CFL blow-up
// Each reinitialisation moves a curved front by a fraction of a cell; doing it every
// sub-step moved fast-burning cores (many sub-steps per frame) measurably, in the
// nozzle relations. MacCormack transport keeps phi close to a distance in between.
constexpr int kReinitialiseEvery = 4;
constexpr char kStateMagic[8] = {'P', 'Y', 'R', 'E', 'S', 'I', 'M', '2'};

std::string cell_name(Dims d, std::size_t n) {
    const std::size_t i = n % std::size_t(d.nx), j = (n / std::size_t(d.nx)) % std::size_t(d.ny),
                      k = n / (std::size_t(d.nx) * std::size_t(d.ny));
    std::ostringstream s;
    s << "(" << i << ", " << j << ", " << k << ")";
    return s.str();
}

}  // namespace

struct FireSolver::State {
    // Declared first, released last: the grids below are carved from it.
    std::optional<detail::HeapReservation> heap;
    Scene scene;
    Dims cells;
    float dx_m = 0;
    Dims scalar_cells;
    float scalar_h_m = 0;
    float band_m = 0;

    // Evolving state (saved by save_state).
    MacGrid u;              // velocity of the phase each face lies in
    Field3 phi;             // Nguyen's level set, metres, > 0 in the fuel
    Field3 T_K, soot;       // scalar grid
    std::vector<double> p_Pa;
    int frames_done = 0;
    double time_s = 0;

    // Derived from the scene.
    FrontProperties front;
    CombustionModel combustion;
    FluidBoundary boundary;
    std::array<std::vector<float>, 3> fixed_velocity;
    Field3 phi_source;
    PressureSolver solver;
    float max_source_speed = 0;

    // Per-step buffers kept between steps (no allocation in the loop).
    MacGrid u_fuel, u_hot, u_new, u_forward;  // u_forward: MacCormack's first step
    Field3 phi_new, T_coarse;
    FacePhases faces_old, faces_new;
    NormalField normals;
    bool faces_current = false;  // normals and faces_new hold phi's (set by a sub-step)
    ScalarWorkspace scalar_ws;
    MixingWorkspace mixing_ws;
    VorticityWorkspace vorticity_ws;
    ReinitialiseWorkspace reinitialise_ws;
    LevelSetAdvectionWorkspace level_set_ws;
    ProjectionWorkspace projection_ws;

    void apply_sources(Field3& level_set) const {
        const std::size_t size = level_set.data().size();
#pragma omp parallel for schedule(static) if (parallel_worth(size))
        for (std::size_t n = 0; n < size; ++n) level_set[n] = std::max(level_set[n], phi_source[n]);
    }
    // The faces with prescribed velocity (walls, nozzles), listed once.
    std::array<std::vector<std::size_t>, 3> fixed_faces;
    void apply_fixed_velocity(MacGrid& vel) const {
        for (int a = 0; a < 3; ++a) {
            std::vector<float>& d = vel.component(a).data();
            for (const std::size_t n : fixed_faces[std::size_t(a)]) d[n] = fixed_velocity[a][n];
        }
    }
    // reinitialise_now: phi is brought back to a signed distance at the end of this
    // sub-step (every kReinitialiseEvery sub-steps and at a frame's last one).
    void substep(float dt_s, bool reinitialise_now, StepStats& stats);
    void check_finite() const;
};

std::uint64_t FireSolver::state_bytes(const Scene& scene) {
    // About 306 bytes per velocity cell (state, workspaces, the multigrid hierarchy) and
    // 24 per scalar cell (temperature, soot and their advection buffers).
    const std::uint64_t velocity_cells =
        std::uint64_t(scene.cells[0]) * std::uint64_t(scene.cells[1]) * std::uint64_t(scene.cells[2]);
    const std::uint64_t r = std::uint64_t(std::max(1, scene.scalar_upres));
    return velocity_cells * 306 + velocity_cells * r * r * r * 24;
}

FireSolver::FireSolver(const Scene& scene) : state_(std::make_unique<State>()) {
    State& s = *state_;
    s.scene = scene;
    for (int a = 0; a < 3; ++a)
        if (scene.cells[std::size_t(a)] < 2)
            throw Error(ErrorKind::InvalidArgument, "scene '" + scene.name + "': cells must be >= 2 on every axis");
    if (!(scene.cell_size_m > 0) || scene.scalar_upres < 1 || !(scene.fps > 0) || !(scene.cfl > 0) ||
        !(scene.rho_fuel_kg_per_m3 > 0) || !(scene.rho_hot_kg_per_m3 > 0) || !(scene.T_max_K > scene.T_air_K))
        throw Error(ErrorKind::InvalidArgument, "scene '" + scene.name +
                                                    "': cell_size, scalar_upres, fps, cfl and densities must be > 0 "
                                                    "and T_max above T_air");
    s.cells = Dims{scene.cells[0], scene.cells[1], scene.cells[2]};
    s.dx_m = float(scene.cell_size_m);
    const int r = scene.scalar_upres;
    s.scalar_cells = Dims{s.cells.nx * r, s.cells.ny * r, s.cells.nz * r};
    s.scalar_h_m = s.dx_m / float(r);
    // The solver's arrays from one heap reservation, faulted in up front on all cores
    // instead of page by page during the first step.
    const std::size_t bytes = std::size_t(state_bytes(scene));
    s.heap.emplace(bytes, bytes);
    // The level set's narrow band half-width: max(6, CFL + 4) velocity cells, so a
    // sub-step's travel stays inside it, and at least a cell past the soot inception
    // length, so the distance behind the front is known where soot starts; phi is
    // clamped to +-band beyond. (The first term in float, as it always was: the
    // figure scenes' runs stay bitwise those measured.)
    s.band_m = std::max(float(std::max(6.0, scene.cfl + 4.0)) * s.dx_m,
                        float(scene.soot_inception_length_m()) + s.dx_m);

    s.front.S_m_per_s = float(scene.flame_speed_m_per_s);
    s.front.rho_f_kg_per_m3 = float(scene.rho_fuel_kg_per_m3);
    s.front.rho_h_kg_per_m3 = float(scene.rho_hot_kg_per_m3);
    s.combustion = CombustionModel::from(scene);

    const Vec3f centred{0.5f, 0.5f, 0.5f};
    s.u = MacGrid(s.cells, s.dx_m);
    s.phi = Field3(s.cells, s.dx_m, centred, -s.band_m);
    s.T_K = Field3(s.scalar_cells, s.scalar_h_m, centred, float(scene.T_air_K));
    s.soot = Field3(s.scalar_cells, s.scalar_h_m, centred, 0.0f);
    s.p_Pa.assign(s.cells.count(), 0.0);

    SourceGeometry geometry = build_sources(scene, s.cells, s.dx_m);
    s.phi_source = std::move(geometry.phi);
    s.boundary = std::move(geometry.boundary);
    s.fixed_velocity = std::move(geometry.fixed_velocity);
    s.max_source_speed = geometry.max_speed_m_per_s;
    for (int a = 0; a < 3; ++a)
        for (std::size_t n = 0; n < s.boundary.fixed[a].size(); ++n)
            if (s.boundary.fixed[a][n]) s.fixed_faces[std::size_t(a)].push_back(n);
    for (int k = 0; k < s.cells.nz; ++k)
        for (int j = 0; j < s.cells.ny; ++j)
            for (int i = 0; i < s.cells.nx; ++i) {
                const double h = double(s.dx_m);
                const Vec3d x{scene.origin_m[0] + (i + 0.5) * h, scene.origin_m[1] + (j + 0.5) * h,
                              scene.origin_m[2] + (k + 0.5) * h};
                for (const FuelSource& region : scene.initial_fuel)
                    s.phi(i, j, k) = std::max(s.phi(i, j, k), source_distance_m(region, x, h));
            }
    s.apply_sources(s.phi);
    reinitialise(s.phi, s.band_m);
}

FireSolver::~FireSolver() = default;

int FireSolver::frames_done() const { return state_->frames_done; }
double FireSolver::time_s() const { return state_->time_s; }
const Scene& FireSolver::scene() const { return state_->scene; }
FrameFields FireSolver::fields() const { return {state_->u, state_->phi, state_->T_K, state_->soot}; }

void FireSolver::State::substep(float dt_s, bool reinitialise_now, StepStats& stats) {
    apply_fixed_velocity(u);
    // phi's normals and face phases: from the previous sub-step's end, where phi already
    // holds the sources, or computed here on the first sub-step (and after a resume).
    if (faces_current) {
        std::swap(faces_old, faces_new);
    } else {
        apply_sources(phi);
        level_set_normals(phi, band_m, normals);
        classify_faces(phi, normals, front, band_m, boundary, faces_old);
    }
    phase_velocity(u, faces_old, true, u_fuel);
    phase_velocity(u, faces_old, false, u_hot);

    // Level set: w = u_f + S n, then back to a signed distance.
    advect_level_set(phi, normals, u_fuel, front.S_m_per_s, dt_s, band_m, phi_new, level_set_ws);
    apply_sources(phi_new);
    if (reinitialise_now) reinitialise(phi_new, band_m, reinitialise_ws);
    apply_sources(phi_new);  // the distances recomputed inside a source keep it fuel

    // Velocity and scalars.
    if (scene.velocity_advection == VelocityAdvection::MacCormack)
        advect_velocity_maccormack(u_fuel, u_hot, faces_old, phi, dt_s, u_forward, u_new);
    else
        advect_velocity(u_fuel, u_hot, faces_old, dt_s, u_new);
    advect_scalars({&T_K, &soot}, {float(scene.T_air_K), 0.0f}, u_hot, dt_s, scalar_ws);
    // Sub-grid mixing: below a millikelvin and a soot density of 1e-6 (sigma_a ~1e-5 /m)
    // the gas is ambient air.
    mix_scalars({{&T_K, float(scene.T_air_K), 1e-3f}, {&soot, 0.0f, 1e-6f}}, float(scene.eddy_diffusivity_m2_per_s),
                dt_s, mixing_ws);
    update_combustion(phi_new, T_K, soot, combustion, dt_s);

    level_set_normals(phi_new, band_m, normals);
    classify_faces(phi_new, normals, front, band_m, boundary, faces_new);
    convert_swept_faces(faces_old, faces_new, u_new);

    // Forces: buoyancy and the confinement's weight from the temperature averaged down
    // to the velocity cells.
    const int r = scene.scalar_upres;
    const Field3* T_for_buoyancy = &T_K;
    if (r > 1) {
        if (!(T_coarse.dims() == cells)) T_coarse = Field3(cells, dx_m, {0.5f, 0.5f, 0.5f});
        const float inv = 1.0f / float(r * r * r);
#pragma omp parallel for schedule(static) if (parallel_worth(cells.count()))
        for (int k = 0; k < cells.nz; ++k)
            for (int j = 0; j < cells.ny; ++j)
                for (int i = 0; i < cells.nx; ++i) {
                    float sum = 0.0f;
                    for (int c = 0; c < r; ++c)
                        for (int b = 0; b < r; ++b)
                            for (int a = 0; a < r; ++a) sum += T_K(i * r + a, j * r + b, k * r + c);
                    T_coarse(i, j, k) = sum * inv;
                }
        T_for_buoyancy = &T_coarse;
    }
    add_buoyancy(u_new, *T_for_buoyancy, float(scene.buoyancy_alpha_m_per_s2_K), float(scene.T_air_K), dt_s);
    const ConfinementStrength eps{float(scene.vorticity_eps_fuel), float(scene.vorticity_eps_hot),
                                  float(scene.T_air_K), float(scene.T_max_K)};
    add_vorticity_confinement(u_new, phi_new, *T_for_buoyancy, eps, dt_s, vorticity_ws);
    apply_fixed_velocity(u_new);

    const ProjectionResult pr = project(u_new, phi_new, faces_new, boundary, front, dt_s, scene.pressure_tolerance,
                                        solver, p_Pa, projection_ws);
    stats.pressure_iterations_max = std::max(stats.pressure_iterations_max, pr.solve.iterations);
    stats.pressure_residual_max = std::max(stats.pressure_residual_max, pr.solve.relative_residual);

    std::swap(u, u_new);
    std::swap(phi, phi_new);
    faces_current = true;  // normals and faces_new now describe phi
}

void FireSolver::State::check_finite() const {
    auto check = [&](const std::vector<float>& d, Dims dims, const char* field) {
        for (std::size_t n = 0; n < d.size(); ++n)
            if (!std::isfinite(d[n]))
                throw Error(ErrorKind::Numerical, "simulation diverged in frame " + std::to_string(frames_done + 1) +
                                                      ": field '" + field + "' is " + std::to_string(d[n]) +
                                                      " at cell " + cell_name(dims, n));
    };
    const char* names[3] = {"vel.x", "vel.y", "vel.z"};
    for (int a = 0; a < 3; ++a) check(u.component(a).data(), u.component(a).dims(), names[a]);
    check(phi.data(), cells, "fuel");
    check(T_K.data(), scalar_cells, "temperature");
    check(soot.data(), scalar_cells, "density");
}

StepStats FireSolver::advance_frame() {
    State& s = *state_;
    StepStats stats;
    const double frame_dt = 1.0 / s.scene.fps;
    // Sub-steps from the CFL number with the fastest of: the flow, the sources, and
    // the front (S plus the expansion jump K S).
    const double S = double(s.front.S_m_per_s);
    const double expansion = std::fabs(double(s.front.K())) * S + S;
    double t = 0.0;
    while (t < frame_dt * (1.0 - 1e-9)) {
        const double speed = std::max({double(s.u.max_abs()), double(s.max_source_speed)}) + expansion;
        stats.max_speed_m_per_s = std::max(stats.max_speed_m_per_s, speed);
        double dt = speed > 0 ? s.scene.cfl * double(s.dx_m) / speed : frame_dt;
        const double remaining = frame_dt - t;
        // Split what is left evenly to avoid a sliver of a last step.
        const double steps_left = std::ceil(remaining / dt - 1e-9);
        dt = remaining / std::max(1.0, steps_left);
        if (stats.substeps >= kMaxSubstepsPerFrame || !std::isfinite(speed)) {
            std::size_t worst = 0;
            int axis = 0;
            float worst_v = -1.0f;
            for (int a = 0; a < 3; ++a)
                for (std::size_t n = 0; n < s.u.component(a).data().size(); ++n) {
                    const float v = std::fabs(s.u.component(a)[n]);
                    if (!(v <= worst_v)) { worst_v = v; worst = n; axis = a; }
                }
            // Either a speed that is not finite, or one so high that the sub-steps it
            // needs, cfl·dx/speed each, do not fit in the frame: both the flow's
            // fastest face and the step's speed bound are named (a tiny cfl or a
            // huge expansion can exhaust the sub-steps with the flow itself at rest).
            char bound[160];
            std::snprintf(bound, sizeof bound,
                          " (%d sub-steps at cfl %g with a speed bound of %g m/s: flow, sources and front "
                          "expansion %g m/s)",
                          stats.substeps, s.scene.cfl, speed, expansion);
            throw Error(ErrorKind::Numerical, "CFL blow-up in frame " + std::to_string(s.frames_done + 1) +
                                                  ": field 'vel' reaches " + std::to_string(worst_v) +
                                                  " m/s at face " + cell_name(s.u.component(axis).dims(), worst) +
                                                  " of axis " + std::to_string(axis) + bound);
        }
        const bool last = steps_left <= 1.0;
        s.substep(float(dt), last || stats.substeps % kReinitialiseEvery == kReinitialiseEvery - 1, stats);
        ++stats.substeps;
        t += dt;
    }
    s.check_finite();
    ++s.frames_done;
    s.time_s = double(s.frames_done) / s.scene.fps;
    return stats;
}

FrameOutput FireSolver::output() const {
    const State& s = *state_;
    FrameOutput out;
    out.origin_m = s.scene.origin_m;
    out.scalar_cells = s.scalar_cells;
    out.scalar_h_m = s.scalar_h_m;
    out.velocity_cells = s.cells;
    out.velocity_h_m = s.dx_m;
    out.T_air_K = s.scene.T_air_K;
    out.band_m = s.band_m;

    // density = sigma_a / (1 1/m): soot plus the hot-gas term (docs/simulator.md).
    const std::size_t ns = s.scalar_cells.count();
    out.sigma_a_per_m.resize(ns);
    out.flame.resize(ns);
#pragma omp parallel for schedule(static) if (parallel_worth(ns))
    for (std::size_t n = 0; n < ns; ++n) {
        out.sigma_a_per_m[n] = s.combustion.sigma_a_per_m(s.soot[n], s.T_K[n]);
        out.flame[n] = s.combustion.flame(s.T_K[n]);
    }
    out.T_K = s.T_K.data();
    out.phi_m = s.phi.data();
    out.velocity_m_per_s.resize(s.cells.count());
    std::size_t n = 0;
    for (int k = 0; k < s.cells.nz; ++k)
        for (int j = 0; j < s.cells.ny; ++j)
            for (int i = 0; i < s.cells.nx; ++i, ++n) out.velocity_m_per_s[n] = s.u.cell_centred(i, j, k);
    return out;
}

namespace {

template <typename T>
void write_floats(std::ostream& out, const std::vector<T>& v) {
    const std::uint64_t n = v.size();
    out.write(reinterpret_cast<const char*>(&n), sizeof n);
    out.write(reinterpret_cast<const char*>(v.data()), std::streamsize(n * sizeof(T)));
}

std::string fmt_bound(double bound) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", bound);
    return text;
}

// Each field's values lie within `bound` in magnitude: a state beyond it (finite, but
// faster than any fire, hotter than any flame) could only come from a damaged file, and
// would end in a CFL blow-up at the first step rather than a clear refusal.
template <typename T>
void read_floats(std::istream& in, std::vector<T>& v, const char* what, double bound) {
    std::uint64_t n = 0;
    in.read(reinterpret_cast<char*>(&n), sizeof n);
    if (!in || n != v.size())
        throw Error(ErrorKind::InputFile, std::string("solver state: field '") + what +
                                              "' is missing or has the wrong size for this scene");
    in.read(reinterpret_cast<char*>(v.data()), std::streamsize(n * sizeof(T)));
    if (!in) throw Error(ErrorKind::InputFile, std::string("solver state: field '") + what + "' is truncated");
    const auto out_of_range = [bound](T x) { return !(std::abs(double(x)) <= bound); };  // NaN too
    const auto bad = std::find_if(v.begin(), v.end(), out_of_range);
    if (bad != v.end())
        throw Error(ErrorKind::InputFile, std::string("solver state: field '") + what + "' holds " +
                                              std::to_string(std::count_if(v.begin(), v.end(), out_of_range)) +
                                              " values that are not finite or exceed " + fmt_bound(bound) +
                                              " in magnitude (first at element " + std::to_string(bad - v.begin()) +
                                              ")");
}

}  // namespace

void FireSolver::save_state(std::ostream& out) const {
    const State& s = *state_;
    out.write(kStateMagic, sizeof kStateMagic);
    const std::int32_t header[5] = {s.cells.nx, s.cells.ny, s.cells.nz, s.scene.scalar_upres, s.frames_done};
    out.write(reinterpret_cast<const char*>(header), sizeof header);
    out.write(reinterpret_cast<const char*>(&s.time_s), sizeof s.time_s);
    for (int a = 0; a < 3; ++a) write_floats(out, s.u.component(a).data());
    write_floats(out, s.phi.data());
    write_floats(out, s.T_K.data());
    write_floats(out, s.soot.data());
    write_floats(out, s.p_Pa);
    if (!out) throw Error(ErrorKind::OutputFile, "solver state: write failed");
}

void FireSolver::load_state(std::istream& in) {
    State& s = *state_;
    char magic[sizeof kStateMagic];
    in.read(magic, sizeof magic);
    if (!in || std::memcmp(magic, kStateMagic, sizeof magic) != 0)
        throw Error(ErrorKind::InputFile, "solver state: not a pyre simulator checkpoint");
    std::int32_t header[5];
    in.read(reinterpret_cast<char*>(header), sizeof header);
    if (!in || header[0] != s.cells.nx || header[1] != s.cells.ny || header[2] != s.cells.nz ||
        header[3] != s.scene.scalar_upres || header[4] < 0)
        throw Error(ErrorKind::InputFile, "solver state: grid size or up-res differs from the scene's");
    in.read(reinterpret_cast<char*>(&s.time_s), sizeof s.time_s);
    if (!in || !std::isfinite(s.time_s) || s.time_s < 0.0)
        throw Error(ErrorKind::InputFile, "solver state: the time is missing, negative or not finite");
    // Bounds far beyond any state the solver reaches: 10^4 m/s, 10^6 K, soot 10^6,
    // 10^12 Pa; the level set may hold the sources' "far outside" value, -10^30 m.
    for (int a = 0; a < 3; ++a) read_floats(in, s.u.component(a).data(), "vel", 1e4);
    read_floats(in, s.phi.data(), "fuel", 1e31);
    read_floats(in, s.T_K.data(), "temperature", 1e6);
    read_floats(in, s.soot.data(), "soot", 1e6);
    read_floats(in, s.p_Pa, "pressure", 1e12);
    if (in.peek() != std::char_traits<char>::eof())
        throw Error(ErrorKind::InputFile, "solver state: bytes follow the last field (not this scene's state)");
    s.frames_done = header[4];
    s.faces_current = false;
}

}  // namespace pyre::sim
