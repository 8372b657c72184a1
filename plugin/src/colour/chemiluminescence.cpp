#include "pyre/colour/chemiluminescence.hpp"

#include "pyre/core/error.hpp"

#include <algorithm>
#include <cmath>

namespace pyre {

namespace {

// ∫ of the unit-area Gaussian N(centre, sigma) over [a, b] (nm).
double gaussian_mass(double centre, double sigma, double a, double b) {
    const double k = 1.0 / (sigma * std::sqrt(2.0));
    return 0.5 * (std::erf((b - centre) * k) - std::erf((a - centre) * k));
}

}  // namespace

Chemiluminescence::Chemiluminescence(std::vector<Band> bands, std::string description)
    : bands_(std::move(bands)), description_(std::move(description)) {
    double total = 0.0;
    for (const Band& b : bands_) {
        if (!(b.sigma_nm > 0.0) || !(b.relative >= 0.0) || !(b.upper_nm > b.lower_nm))
            throw Error(ErrorKind::InvalidArgument,
                        "chemiluminescence band '" + b.name + "': needs sigma > 0, relative >= 0, lower < upper");
        total += b.relative;
    }
    if (!(total > 0.0))
        throw Error(ErrorKind::InvalidArgument, "chemiluminescence spectrum: no band carries radiance");
    for (const Band& b : bands_) {
        weights_.push_back(b.relative / total);
        norms_.push_back(1.0 / gaussian_mass(b.centre_nm, b.sigma_nm, b.lower_nm, b.upper_nm));
    }
}

const Chemiluminescence& Chemiluminescence::methane_air_stoichiometric() {
    // Every number: docs/blue_core.md ("The spectrum"). Relative = band-integrated
    // radiance relative to CH* A–X.
    static const Chemiluminescence spectrum(
        {
            {"CH* A-X (0,0)", 431.4, 2.0, 1.00, 431.4 - 12.0, 431.4 + 12.0},
            {"C2* Swan dv=+1", 473.7, 1.5, 0.09, 473.7 - 9.0, 473.7 + 9.0},
            {"C2* Swan dv=0", 516.5, 1.5, 0.50, 516.5 - 9.0, 516.5 + 9.0},
            {"C2* Swan dv=-1", 563.5, 1.5, 0.11, 563.5 - 9.0, 563.5 + 9.0},
            {"CO2* continuum", 400.0, 75.0, 2.00, 350.0, 600.0},
        },
        "methane-air, equivalence ratio 1, 1 atm: CH* 431.4 nm, C2* Swan 473.7/516.5/563.5 nm, "
        "CO2* continuum 350-600 nm (docs/blue_core.md)");
    return spectrum;
}

double Chemiluminescence::spectral_density_per_nm(double lambda_nm) const {
    constexpr double inv_sqrt_2pi = 0.39894228040143267794;
    double s = 0.0;
    for (std::size_t i = 0; i < bands_.size(); ++i) {
        const Band& b = bands_[i];
        if (lambda_nm < b.lower_nm || lambda_nm > b.upper_nm) continue;
        const double z = (lambda_nm - b.centre_nm) / b.sigma_nm;
        s += weights_[i] * norms_[i] * inv_sqrt_2pi / b.sigma_nm * std::exp(-0.5 * z * z);
    }
    return s;
}

double Chemiluminescence::band_fraction(double lambda0_nm, double lambda1_nm) const {
    double f = 0.0;
    for (std::size_t i = 0; i < bands_.size(); ++i) {
        const Band& b = bands_[i];
        const double a = std::max(lambda0_nm, b.lower_nm), c = std::min(lambda1_nm, b.upper_nm);
        if (c > a) f += weights_[i] * norms_[i] * gaussian_mass(b.centre_nm, b.sigma_nm, a, c);
    }
    return f;
}

XYZ Chemiluminescence::xyz_per_unit_radiance(const CieObserver& observer) const {
    // s is per nm; the observer integrates per metre of wavelength: s·1e9 per m.
    return observer.integrate([this](double lambda_nm) { return 1e9 * spectral_density_per_nm(lambda_nm); });
}

std::vector<double> Chemiluminescence::band_fractions(const SpectralBands& bands) const {
    std::vector<double> f(static_cast<std::size_t>(bands.count));
    for (int b = 0; b < bands.count; ++b) f[static_cast<std::size_t>(b)] = band_fraction(bands.lower_nm(b), bands.upper_nm(b));
    return f;
}

}  // namespace pyre
