#pragma once
// Black-body spectra and the CIE 1931 2° standard observer: Planck's law, spectrum →
// XYZ, luminance and spectral band integrals. Wavelengths in nm at the API, spectral
// radiance per metre of wavelength (W·m⁻³·sr⁻¹), SI everywhere else.
#include "pyre/colour/colour.hpp"

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace pyre {

// Planck's law: spectral radiance L_λ(T) = c1L / (λ⁵ (exp(c2/(λT)) − 1)) in W·m⁻³·sr⁻¹,
// with c1L = 2hc² (the seed's Eq. 1 uses 2·C1, C1 = 2πhc², which is the exitance
// constant: a factor π too large for radiance). Zero for T <= 0.
double planck_spectral_radiance(double lambda_nm, double temperature_K);

// Wien's displacement law: the wavelength (nm) where L_λ(T) peaks, from the root of
// x = 5 (1 − e^(−x)) with x = c2/(λT).
double wien_peak_nm(double temperature_K);

// One row of the CIE colour-matching functions.
struct CmfSample {
    double lambda_nm;
    double x_bar, y_bar, z_bar;
};

// The CIE 1931 2° standard observer, 1 nm steps over 360–830 nm, parsed once from the
// table compiled into pyre (plugin/data/cie1931_2deg_cmf.csv, provenance beside it).
class CieObserver {
public:
    // The embedded table (parsed on first use, thread-safe).
    static const CieObserver& cie1931_2deg();
    // Parses CSV text "wavelength_nm,xbar,ybar,zbar" with a header line, rows at
    // equal steps; throws pyre::Error(InputFile) naming `source` on malformed text.
    static CieObserver parse_csv(const char* text, const char* source);

    const std::vector<CmfSample>& samples() const { return samples_; }
    double lambda_min_nm() const { return samples_.front().lambda_nm; }
    double lambda_max_nm() const { return samples_.back().lambda_nm; }
    double step_nm() const { return step_nm_; }

    // The CMFs at `lambda_nm`, linearly interpolated; zero outside the table.
    CmfSample at(double lambda_nm) const;

    // ∫ L_λ (x̄, ȳ, z̄) dλ as the table's rectangle sum (Δλ = step, in metres), for a
    // spectral radiance L_λ(λ_nm) in W·m⁻³·sr⁻¹: XYZ in W·m⁻²·sr⁻¹.
    XYZ integrate(const std::function<double(double lambda_nm)>& L_lambda) const;
    // Σ (x̄, ȳ, z̄)·Δλ[nm]: the XYZ of an equal-energy spectrum of 1 per nm.
    XYZ equal_energy_white() const;

private:
    std::vector<CmfSample> samples_;
    double step_nm_ = 1.0;
};

// The XYZ of a black body at `temperature_K` by direct integration of Planck's law
// against the observer (W·m⁻²·sr⁻¹). Slow (471 exp): tables use it, voxels do not.
XYZ blackbody_xyz(double temperature_K, const CieObserver& observer = CieObserver::cie1931_2deg());

// Photometric luminance in cd/m² of a radiometric XYZ: K_m · Y (K_m = 683.002 lm/W).
double luminance_cd_per_m2(const XYZ& radiometric);

// ∫ L_λ(T) dλ over [lambda0_nm, lambda1_nm] in W·m⁻²·sr⁻¹ (adaptive Simpson, relative
// accuracy ≈ 1e-10).
double planck_band_radiance(double lambda0_nm, double lambda1_nm, double temperature_K);

// N equal spectral bands covering [lambda_min_nm, lambda_max_nm].
struct SpectralBands {
    double lambda_min_nm = 380.0;
    double lambda_max_nm = 780.0;
    int count = 0;

    double width_nm() const { return (lambda_max_nm - lambda_min_nm) / count; }
    double lower_nm(int band) const { return lambda_min_nm + band * width_nm(); }
    double upper_nm(int band) const { return lambda_min_nm + (band + 1) * width_nm(); }
    double centre_nm(int band) const { return lambda_min_nm + (band + 0.5) * width_nm(); }
    // Grid names `emission_<centre>nm`: the centre in whole nm, or with one decimal
    // when whole nm would give two bands the same name.
    std::vector<std::string> grid_names(const std::string& prefix = "emission_") const;
    // XYZ of a spectrum given as band integrals (W·m⁻²·sr⁻¹ each, spectrum constant
    // within each band): Σ_b B_b · mean_band(x̄, ȳ, z̄).
    XYZ xyz_from_band_integrals(const std::vector<double>& band_integrals,
                                const CieObserver& observer = CieObserver::cie1931_2deg()) const;
};

}  // namespace pyre
