#pragma once
// A fire scene: every parameter of the Nguyen02 simulator, in SI units.
// Parsed from TOML by scene_file.cpp (keys carry their units in their names, e.g.
// `flame_speed_m_per_s`); the solver consumes this struct and nothing else.
#include <array>
#include <string>
#include <vector>

namespace pyre::sim {

using Vec3d = std::array<double, 3>;

enum class SourceShape { Sphere, Box, Disc };

// How velocity is carried by itself: the first-order semi-Lagrangian trace, or with
// MacCormack's correction (less numerical viscosity, about twice the advection's cost).
enum class VelocityAdvection { SemiLagrangian, MacCormack };

// A fuel injector: fuel (phi > 0 in Nguyen's sign) is kept inside the shape and
// injected at `speed_m_per_s` along `direction` (unit vector, default +y).
struct FuelSource {
    SourceShape shape = SourceShape::Sphere;
    Vec3d centre_m{0.0, 0.0, 0.0};    // world position (domain origin at 0)
    double radius_m = 0.1;            // sphere, disc
    Vec3d half_size_m{0.1, 0.1, 0.1}; // box
    Vec3d direction{0.0, 1.0, 0.0};   // injection direction (disc normal)
    double speed_m_per_s = 1.0;       // v_f: fuel injection speed
};

// Temperature curve near the front (Nguyen02 Sec. 4.3, Fig. 5): T rises from
// T_ignition to T_max over `rise_time_s` of time since reaction, then cools.
struct TemperatureCurve {
    double rise_time_s = 0.02;
};

struct Scene {
    std::string name = "default";

    // Domain: [origin, origin + cells * cell_size] metres, y up.
    Vec3d origin_m{0.0, 0.0, 0.0};
    std::array<int, 3> cells{32, 64, 32};  // velocity (MAC) resolution
    double cell_size_m = 1.0 / 32.0;       // velocity cell size
    int scalar_upres = 1;                  // scalar grids are this many times finer

    std::vector<FuelSource> sources;
    // Regions filled with still fuel at t = 0 and then left to burn (no injection;
    // speed_m_per_s and direction are ignored). Empty by default.
    std::vector<FuelSource> initial_fuel;

    // Nguyen02 Sec. 3-4.
    double flame_speed_m_per_s = 0.1;       // S
    double rho_fuel_kg_per_m3 = 1.0;        // ρ_f
    double rho_hot_kg_per_m3 = 0.2;         // ρ_h
    double T_air_K = 300.0;
    double T_ignition_K = 1000.0;
    double T_max_K = 2000.0;
    TemperatureCurve temperature_curve;
    double cooling_c_T_per_s = 3000.0;      // c_T in Eq. 8 (K/s at T_max)
    double buoyancy_alpha_m_per_s2_K = 0.15;// α: buoyancy accel per kelvin above T_air
    double vorticity_eps_fuel = 0.5;        // ε for the fuel (dimensionless, Fedkiw01)
    double vorticity_eps_hot = 2.0;         // ε for the hot products
    double soot_yield_per_s = 1.0;          // soot produced per second in hot products
    double soot_decay_per_s = 0.2;          // soot dissipation
    double soot_inception_time_s = 0.0;     // time since reaction before soot forms
    double eddy_diffusivity_m2_per_s = 0.0; // sub-grid mixing of heat and soot with the air
    double sigma_a_soot_per_m = 20.0;       // σa per unit soot density (1/m)
    double sigma_a_hot_gas_per_m = 2.0;     // σa of hot products at T_max (1/m)
    bool low_oxygen_smoke = false;          // the seed's "future work: smoke"
    // Domain boundaries: the floor (y = 0) is a wall, the top always open (p = 0
    // outside). The four sides (x and z faces) are open when true, walls when false.
    bool open_sides = true;

    // Time.
    double duration_s = 2.0;
    double fps = 24.0;
    double cfl = 1.0;                       // CFL number incl. the expansion speed
    double pressure_tolerance = 1e-6;       // MGPCG relative residual
    VelocityAdvection velocity_advection = VelocityAdvection::SemiLagrangian;

    // Output.
    int emission_bands = 8;                 // spectral band grids per frame (0: none)
    double adapt_white_K = 0.0;             // 0: derived from T_max (see docs)
    // Checkpoints (DIR/.checkpoint) at frame boundaries: every N frames (0: not by
    // frames) and once this much wall-clock time has passed since the last (0: not by
    // time); a run that stops before the scene's last frame always leaves one.
    int checkpoint_every_frames = 0;
    double checkpoint_every_s = 60.0;

    int frame_count() const { return static_cast<int>(duration_s * fps + 0.5); }
    // Distance behind the front before burnt gas makes soot: the distance the products
    // travel in soot_inception_time_s, (rho_f/rho_h) S t (the rise curve's reading of
    // time since reaction as distance behind the front).
    double soot_inception_length_m() const {
        return rho_fuel_kg_per_m3 / rho_hot_kg_per_m3 * flame_speed_m_per_s * soot_inception_time_s;
    }
};

}  // namespace pyre::sim
