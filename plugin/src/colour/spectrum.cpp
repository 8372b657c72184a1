#include "pyre/colour/spectrum.hpp"

#include "pyre/core/constants.hpp"
#include "pyre/core/error.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <sstream>

namespace pyre {

namespace embedded {
extern const char cie1931_2deg_cmf_csv[];
}

double planck_spectral_radiance(double lambda_nm, double temperature_K) {
    if (!(temperature_K > 0.0) || !(lambda_nm > 0.0)) return 0.0;
    const double lambda_m = lambda_nm * 1e-9;
    const double x = constants::c2_m_K / (lambda_m * temperature_K);
    const double l5 = lambda_m * lambda_m * lambda_m * lambda_m * lambda_m;
    // c1L = 2hc² (radiance); the seed's 2·C1 with C1 = 2πhc² is the exitance form.
    return constants::c1L_W_m2_per_sr / (l5 * std::expm1(x));
}

double wien_peak_nm(double temperature_K) {
    // Newton on g(x) = x − 5(1 − e^−x); root x ≈ 4.965114.
    double x = 5.0;
    for (int i = 0; i < 50; ++i) {
        const double g = x - 5.0 * (1.0 - std::exp(-x));
        const double dg = 1.0 - 5.0 * std::exp(-x);
        const double step = g / dg;
        x -= step;
        if (std::abs(step) < 1e-15) break;
    }
    return constants::c2_m_K / (x * temperature_K) * 1e9;
}

CieObserver CieObserver::parse_csv(const char* text, const char* source) {
    CieObserver obs;
    std::istringstream in(text);
    std::string line;
    int line_no = 0;
    while (std::getline(in, line)) {
        ++line_no;
        if (line.empty() || line[0] == '#') continue;
        if (line_no == 1 && line.find("wavelength") != std::string::npos) continue;
        CmfSample s{};
        if (std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf", &s.lambda_nm, &s.x_bar, &s.y_bar,
                        &s.z_bar) != 4)
            throw Error(ErrorKind::InputFile, std::string(source) + ": line " +
                                                  std::to_string(line_no) +
                                                  " is not 'wavelength_nm,xbar,ybar,zbar'");
        obs.samples_.push_back(s);
    }
    if (obs.samples_.size() < 2)
        throw Error(ErrorKind::InputFile, std::string(source) + ": fewer than two rows");
    obs.step_nm_ = obs.samples_[1].lambda_nm - obs.samples_[0].lambda_nm;
    for (size_t i = 1; i < obs.samples_.size(); ++i)
        if (std::abs(obs.samples_[i].lambda_nm - obs.samples_[i - 1].lambda_nm - obs.step_nm_) >
            1e-9)
            throw Error(ErrorKind::InputFile,
                        std::string(source) + ": wavelengths are not equally spaced at row " +
                            std::to_string(i + 1));
    return obs;
}

const CieObserver& CieObserver::cie1931_2deg() {
    static const CieObserver observer =
        parse_csv(embedded::cie1931_2deg_cmf_csv, "embedded cie1931_2deg_cmf.csv");
    return observer;
}

CmfSample CieObserver::at(double lambda_nm) const {
    if (lambda_nm < lambda_min_nm() || lambda_nm > lambda_max_nm()) return {lambda_nm, 0, 0, 0};
    const double s = (lambda_nm - lambda_min_nm()) / step_nm_;
    size_t i = static_cast<size_t>(s);
    if (i >= samples_.size() - 1) i = samples_.size() - 2;
    const double w = s - static_cast<double>(i);
    const CmfSample& a = samples_[i];
    const CmfSample& b = samples_[i + 1];
    return {lambda_nm, a.x_bar + w * (b.x_bar - a.x_bar), a.y_bar + w * (b.y_bar - a.y_bar),
            a.z_bar + w * (b.z_bar - a.z_bar)};
}

XYZ CieObserver::integrate(const std::function<double(double)>& L_lambda) const {
    const double dlambda_m = step_nm_ * 1e-9;
    XYZ sum;
    for (const CmfSample& s : samples_) {
        const double L = L_lambda(s.lambda_nm);
        sum.X += L * s.x_bar;
        sum.Y += L * s.y_bar;
        sum.Z += L * s.z_bar;
    }
    return dlambda_m * sum;
}

XYZ CieObserver::equal_energy_white() const {
    XYZ sum;
    for (const CmfSample& s : samples_) sum += XYZ{s.x_bar, s.y_bar, s.z_bar};
    return step_nm_ * sum;
}

XYZ blackbody_xyz(double temperature_K, const CieObserver& observer) {
    return observer.integrate(
        [temperature_K](double lambda_nm) { return planck_spectral_radiance(lambda_nm, temperature_K); });
}

double luminance_cd_per_m2(const XYZ& radiometric) {
    return constants::K_m_lm_per_W * radiometric.Y;
}

namespace {
// Adaptive Simpson on [a, b] (nm) of L_λ(T) dλ with λ in nm; scaled to metres by the caller.
double simpson(double a, double fa, double m, double fm, double b, double fb, double whole,
               double T, double tol, int depth) {
    const double lm = 0.5 * (a + m), rm = 0.5 * (m + b);
    const double flm = planck_spectral_radiance(lm, T), frm = planck_spectral_radiance(rm, T);
    const double left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
    const double right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
    const double delta = left + right - whole;
    if (depth <= 0 || std::abs(delta) <= 15.0 * tol) return left + right + delta / 15.0;
    return simpson(a, fa, lm, flm, m, fm, left, T, 0.5 * tol, depth - 1) +
           simpson(m, fm, rm, frm, b, fb, right, T, 0.5 * tol, depth - 1);
}
}  // namespace

double planck_band_radiance(double lambda0_nm, double lambda1_nm, double temperature_K) {
    if (!(temperature_K > 0.0) || !(lambda1_nm > lambda0_nm)) return 0.0;
    const double a = lambda0_nm, b = lambda1_nm, m = 0.5 * (a + b);
    const double fa = planck_spectral_radiance(a, temperature_K);
    const double fm = planck_spectral_radiance(m, temperature_K);
    const double fb = planck_spectral_radiance(b, temperature_K);
    const double whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
    const double tol = 1e-11 * std::abs(whole) + 1e-300;
    return simpson(a, fa, m, fm, b, fb, whole, temperature_K, tol, 40) * 1e-9;
}

std::vector<std::string> SpectralBands::grid_names(const std::string& prefix) const {
    std::vector<std::string> whole, tenth;
    std::set<std::string> seen;
    bool collide = false;
    char buf[64];
    for (int b = 0; b < count; ++b) {
        std::snprintf(buf, sizeof buf, "%.0f", centre_nm(b));
        whole.push_back(prefix + buf + "nm");
        if (!seen.insert(whole.back()).second) collide = true;
        std::snprintf(buf, sizeof buf, "%.1f", centre_nm(b));
        tenth.push_back(prefix + buf + "nm");
    }
    return collide ? tenth : whole;
}

XYZ SpectralBands::xyz_from_band_integrals(const std::vector<double>& band_integrals,
                                           const CieObserver& observer) const {
    XYZ sum;
    const int sub = 64;  // CMF average over each band, by midpoint sub-samples
    for (int b = 0; b < count && b < static_cast<int>(band_integrals.size()); ++b) {
        XYZ mean;
        for (int k = 0; k < sub; ++k) {
            const CmfSample s = observer.at(lower_nm(b) + (k + 0.5) * width_nm() / sub);
            mean += XYZ{s.x_bar, s.y_bar, s.z_bar};
        }
        sum += (band_integrals[static_cast<size_t>(b)] / sub) * mean;
    }
    return sum;
}

}  // namespace pyre
