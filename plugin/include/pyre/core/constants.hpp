#pragma once
// Every physical constant pyre uses, named once, with its units (CODATA 2018).

namespace pyre::constants {

inline constexpr double h_J_s = 6.62607015e-34;       // Planck constant
inline constexpr double c_m_per_s = 299792458.0;      // speed of light in vacuum
inline constexpr double k_B_J_per_K = 1.380649e-23;   // Boltzmann constant
// First radiation constant for spectral radiance, c1L = 2hc² (W·m²·sr⁻¹).
inline constexpr double c1L_W_m2_per_sr = 2.0 * h_J_s * c_m_per_s * c_m_per_s;
// Second radiation constant c2 = hc/k_B, as tabulated for colorimetry (m·K).
inline constexpr double c2_m_K = 1.4388e-2;
// Maximum luminous efficacy of photopic vision (lm/W).
inline constexpr double K_m_lm_per_W = 683.002;
inline constexpr double pi = 3.14159265358979323846;

}  // namespace pyre::constants
