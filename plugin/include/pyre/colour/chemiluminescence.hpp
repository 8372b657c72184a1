#pragma once
// Chemiluminescence of the reaction zone (the blue core's sheet): the normalised
// spectrum of a premixed methane–air flame at equivalence ratio 1 and 1 atm, as a
// few narrow Gaussian bands on a broad CO2* continuum. The band positions, widths and
// relative strengths, and the default sheet radiance, are cited in docs/blue_core.md.
//
// Units: the spectrum s(λ) is per nm and integrates to 1 over all wavelengths, so
// S · s(λ) is the spectral radiance of a sheet of total radiance S (W·m⁻²·sr⁻¹) and,
// smeared over a volume by a surface delta, S · δ · s(λ) is a spectral emission per
// metre of path (W·m⁻³·sr⁻¹ per nm), as the black-body emission is.
#include "pyre/colour/colour.hpp"
#include "pyre/colour/spectrum.hpp"

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

namespace pyre {

class Chemiluminescence {
public:
    // One emitter: a Gaussian of standard deviation sigma_nm at centre_nm, truncated
    // to [lower_nm, upper_nm] (the continuum; bands: ±6 σ) and renormalised there,
    // carrying `relative` of the CH* band's radiance.
    struct Band {
        std::string name;
        double centre_nm, sigma_nm, relative;
        double lower_nm, upper_nm;
    };

    // Methane–air, equivalence ratio 1, 1 atm (docs/blue_core.md for every number).
    static const Chemiluminescence& methane_air_stoichiometric();

    // The default sheet radiance: total chemiluminescent radiance of one flame front
    // seen along its normal, W·m⁻²·sr⁻¹ (docs/blue_core.md).
    static constexpr double default_sheet_radiance_W_per_m2_sr = 1.1;

    explicit Chemiluminescence(std::vector<Band> bands, std::string description);

    const std::vector<Band>& bands() const { return bands_; }
    const std::string& description() const { return description_; }

    // s(λ) in 1/nm: Σ_b w_b · g_b(λ), ∫ s dλ = 1 (w_b = relative_b / Σ relative).
    double spectral_density_per_nm(double lambda_nm) const;
    // ∫ s dλ over [lambda0_nm, lambda1_nm] (exact, from erf): the fraction of the
    // total radiance that falls in that band.
    double band_fraction(double lambda0_nm, double lambda1_nm) const;
    // The fraction carried by emitter `band` (its weight w_b).
    double weight(std::size_t band) const { return weights_[band]; }

    // ∫ s(λ) (x̄, ȳ, z̄) dλ[m] against the observer's table (rectangle rule at the
    // table's step, as black bodies are integrated): the XYZ, in W·m⁻²·sr⁻¹, of a
    // sheet of unit total radiance.
    XYZ xyz_per_unit_radiance(const CieObserver& observer = CieObserver::cie1931_2deg()) const;
    // The fraction of the total radiance in each of `bands` (band_fraction per band).
    std::vector<double> band_fractions(const SpectralBands& bands) const;

private:
    std::vector<Band> bands_;
    std::vector<double> weights_;  // relative / Σ relative
    std::vector<double> norms_;    // 1 / (∫ of the untruncated Gaussian over [lower, upper])
    std::string description_;
};

// The smoothed surface delta of a level set (Osher & Fedkiw 2003, §1.5, Eq. 1.23,
// with their ε = 1.5 Δx): δ_ε(φ) = (1 + cos(π φ/ε)) / (2ε) for |φ| < ε, else 0, in
// 1/m for φ and ε in metres. ∫ δ_ε(φ(x)) |∇φ| dV = area of {φ = 0}; sampled at a
// spacing h with ε = 1.5 h the discrete sum along an axis-aligned normal is exact.
inline double smoothed_delta_per_m(double phi_m, double epsilon_m) {
    if (!(phi_m > -epsilon_m && phi_m < epsilon_m)) return 0.0;
    constexpr double pi = 3.14159265358979323846;
    return (1.0 + std::cos(pi * phi_m / epsilon_m)) / (2.0 * epsilon_m);
}

}  // namespace pyre
