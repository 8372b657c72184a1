// Colour science: Planck's law, the CIE observer, black-body chromaticities and the
// temperature table, against hand-computed and published values.
#include "pyre/colour/colour.hpp"
#include "pyre/core/constants.hpp"
#include "pyre/colour/spectrum.hpp"
#include "pyre/colour/temperature_table.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

using namespace pyre;

namespace {
constexpr double planck_rel_tol = 1e-6;
constexpr double cie_sum_abs_tol = 1e-6;
constexpr double chromaticity_abs_tol = 1e-6;     // vs docs/colour.md's 6-decimal checks
constexpr double independent_xy_tol = 1e-9;       // vs the test's own integration
constexpr double table_rel_tol = 1e-4;            // table vs direct integration

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

// The test's own black-body integration: the repo's CSV read directly, Planck in long
// double with literal CODATA constants, 1 nm rectangle rule.
struct IndependentObserver {
    std::vector<std::array<long double, 4>> rows;
    IndependentObserver() {
        std::ifstream in(std::string(PYRE_SOURCE_DIR) + "/plugin/data/cie1931_2deg_cmf.csv");
        std::string line;
        std::getline(in, line);
        while (std::getline(in, line)) {
            std::array<long double, 4> r{};
            std::istringstream s(line);
            char comma;
            s >> r[0] >> comma >> r[1] >> comma >> r[2] >> comma >> r[3];
            rows.push_back(r);
        }
    }
    XYZ blackbody(long double T) const {
        const long double h = 6.62607015e-34L, c = 299792458.0L, c2 = 1.4388e-2L;
        long double X = 0, Y = 0, Z = 0;
        for (const auto& r : rows) {
            const long double l = r[0] * 1e-9L;
            const long double L = 2 * h * c * c / (std::pow(l, 5) * std::expm1(c2 / (l * T)));
            X += L * r[1];
            Y += L * r[2];
            Z += L * r[3];
        }
        return {double(X * 1e-9L), double(Y * 1e-9L), double(Z * 1e-9L)};
    }
};
}  // namespace

TEST_CASE("Planck spectral radiance matches hand-computed values", "[colour][planck]") {
    // L = 2hc² / (λ⁵ (exp(c2/λT) − 1)), evaluated to 40 digits (W·m⁻³·sr⁻¹).
    struct Case { double lambda_nm, T_K, L; };
    const Case cases[] = {{500, 2000, 2.150050440474e+09},
                          {650, 1500, 4.004151997877e+08},
                          {1000, 1000, 6.718907626480e+07},
                          {400, 6500, 4.613471260802e+13},
                          {555, 2042, 6.931929695638e+09}};
    for (const auto& c : cases) {
        INFO("lambda " << c.lambda_nm << " nm, T " << c.T_K << " K");
        CHECK(rel(planck_spectral_radiance(c.lambda_nm, c.T_K), c.L) < planck_rel_tol);
    }
    CHECK(planck_spectral_radiance(500, 0.0) == 0.0);
    CHECK(planck_spectral_radiance(500, -10.0) == 0.0);
}

TEST_CASE("Wien peak: the maximum of L_lambda lies at b/T", "[colour][planck]") {
    // b = c2 / 4.965114231744276 (root of x = 5(1 − e^−x)).
    const double b_m_K = constants::c2_m_K / 4.965114231744276;
    for (double T : {800.0, 1500.0, 3000.0, 6500.0}) {
        const double peak = wien_peak_nm(T);
        CHECK(rel(peak, b_m_K / T * 1e9) < 1e-12);
        const double L = planck_spectral_radiance(peak, T);
        CHECK(L > planck_spectral_radiance(peak * (1 - 1e-4), T));
        CHECK(L > planck_spectral_radiance(peak * (1 + 1e-4), T));
    }
}

TEST_CASE("CIE 1931 observer: sum of y-bar and the equal-energy white", "[colour][cie]") {
    const CieObserver& cie = CieObserver::cie1931_2deg();
    REQUIRE(cie.samples().size() == 471);
    CHECK(cie.lambda_min_nm() == 360.0);
    CHECK(cie.lambda_max_nm() == 830.0);
    CHECK(cie.step_nm() == 1.0);
    const XYZ E = cie.equal_energy_white();
    CHECK(std::abs(E.Y - 106.856917) < cie_sum_abs_tol);
    const Chromaticity xy = chromaticity(E);
    CHECK(std::abs(xy.x - 0.333314) < chromaticity_abs_tol);
    CHECK(std::abs(xy.y - 0.333288) < chromaticity_abs_tol);
}

TEST_CASE("Planckian chromaticities at 2000 K and 6500 K (docs/colour.md)", "[colour][cie]") {
    const Chromaticity a = chromaticity(blackbody_xyz(2000.0));
    CHECK(std::abs(a.x - 0.526681) < chromaticity_abs_tol);
    CHECK(std::abs(a.y - 0.413296) < chromaticity_abs_tol);
    const Chromaticity b = chromaticity(blackbody_xyz(6500.0));
    CHECK(std::abs(b.x - 0.313528) < chromaticity_abs_tol);
    CHECK(std::abs(b.y - 0.323630) < chromaticity_abs_tol);
}

TEST_CASE("black-body XYZ agrees with an independent integration", "[colour][cie]") {
    const IndependentObserver ref;
    for (double T : {600.0, 1000.0, 1200.0, 1500.0, 1800.0, 2500.0, 3000.0, 4000.0, 10000.0}) {
        INFO("T = " << T << " K");
        const XYZ mine = blackbody_xyz(T), theirs = ref.blackbody(T);
        CHECK(rel(mine.X, theirs.X) < 1e-9);
        CHECK(rel(mine.Y, theirs.Y) < 1e-9);
        CHECK(rel(mine.Z, theirs.Z) < 1e-9);
        const Chromaticity a = chromaticity(mine), b = chromaticity(theirs);
        CHECK(std::abs(a.x - b.x) < independent_xy_tol);
        CHECK(std::abs(a.y - b.y) < independent_xy_tol);
    }
}

TEST_CASE("luminance: a 2042 K black body is about 6.0e5 cd/m2", "[colour][cie]") {
    // 683.002 lm/W × Σ L ȳ Δλ; to 40 digits 5.98474810e5 cd/m².
    CHECK(rel(luminance_cd_per_m2(blackbody_xyz(2042.0)), 5.98474810e5) < 1e-7);
    CHECK(std::abs(luminance_cd_per_m2(blackbody_xyz(2042.0)) - 6.0e5) < 0.01 * 6.0e5);
}

TEST_CASE("temperature table: < 1e-4 relative to direct integration, 500-12000 K",
          "[colour][table]") {
    const TemperatureTable& table = TemperatureTable::blackbody_xyz();
    double worst_double = 0.0, worst_float = 0.0, worst_T = 0.0;
    // Log-spaced temperatures, including points between table samples.
    const int n = 3001;
    for (int i = 0; i < n; ++i) {
        const double T = 500.0 * std::pow(12000.0 / 500.0, double(i) / (n - 1)) * (1.0 + 1e-7 * (i % 7));
        const double Tc = std::min(T, 12000.0);
        const XYZ direct = blackbody_xyz(Tc);
        const XYZ interp = table.xyz(Tc);
        float f[3], g[3];
        table.lookup(static_cast<float>(Tc), f);
        table.lookup_xyz(static_cast<float>(Tc), g);
        for (int c = 0; c < 3; ++c) CHECK(f[c] == Approx(g[c]).epsilon(1e-6));
        const double direct_c[3] = {direct.X, direct.Y, direct.Z};
        const double interp_c[3] = {interp.X, interp.Y, interp.Z};
        for (int c = 0; c < 3; ++c) {
            const double e = rel(interp_c[c], direct_c[c]);
            if (e > worst_double) worst_double = e, worst_T = Tc;
            // The float path also carries the float rounding of T itself.
            const double Tf = double(static_cast<float>(Tc));
            const double direct_f[3] = {blackbody_xyz(Tf).X, blackbody_xyz(Tf).Y, blackbody_xyz(Tf).Z};
            worst_float = std::max(worst_float, rel(double(f[c]), direct_f[c]));
        }
    }
    WARN("temperature table, worst relative error 500-12000 K: " << worst_double << " (double, at "
         << worst_T << " K), " << worst_float << " (float lookup)");
    CHECK(worst_double < table_rel_tol);
    CHECK(worst_float < table_rel_tol);
}

TEST_CASE("temperature table: documented behaviour outside its range", "[colour][table]") {
    const TemperatureTable& table = TemperatureTable::blackbody_xyz();
    float f[3];
    // Below the cutoff: zero emission.
    table.lookup(499.9f, f);
    CHECK((f[0] == 0.0f && f[1] == 0.0f && f[2] == 0.0f));
    table.lookup_xyz(499.9f, f);
    CHECK((f[0] == 0.0f && f[1] == 0.0f && f[2] == 0.0f));
    table.lookup_xyz(std::numeric_limits<float>::quiet_NaN(), f);
    CHECK(f[1] == 0.0f);
    table.lookup_xyz(500.0f, f);
    CHECK(rel(double(f[1]), blackbody_xyz(500.0).Y) < table_rel_tol);
    table.lookup_xyz(1e6f, f);
    CHECK(rel(double(f[1]), blackbody_xyz(TemperatureTable::max_K).Y) < 1e-6);
    table.lookup(0.0f, f);
    CHECK(f[1] == 0.0f);
    CHECK(table.xyz(300.0).Y == 0.0);
    // At the cutoff: the black body's value.
    CHECK(rel(table.xyz(500.0).Y, blackbody_xyz(500.0).Y) < table_rel_tol);
    // Above max_K: clamped to the max_K value.
    CHECK(rel(table.xyz(1e6).Y, blackbody_xyz(TemperatureTable::max_K).Y) < 1e-6);
    table.lookup(1e6f, f);
    CHECK(rel(double(f[1]), blackbody_xyz(TemperatureTable::max_K).Y) < 1e-6);
    // Up to max_K the table still tracks the integral.
    CHECK(rel(table.xyz(30000.0).Y, blackbody_xyz(30000.0).Y) < table_rel_tol);
}

TEST_CASE("spectral bands: names, edges and band integrals", "[colour][bands]") {
    SpectralBands b8{380, 780, 8};
    CHECK(b8.width_nm() == 50.0);
    CHECK(b8.grid_names().front() == "emission_405nm");
    CHECK(b8.grid_names().back() == "emission_755nm");
    SpectralBands b40{380, 780, 40};
    CHECK(b40.grid_names()[0] == "emission_385nm");
    // 400 nm / 3 bands → centres 446.67, 580, 713.33: whole nm are distinct.
    CHECK(SpectralBands{380, 780, 3}.grid_names()[0] == "emission_447nm");
    // 400 bands of 1 nm: centres 380.5, 381.5 ... would collide in whole nm.
    const auto fine = SpectralBands{380, 780, 400}.grid_names();
    CHECK(fine[0] == "emission_380.5nm");
    CHECK(fine[1] == "emission_381.5nm");
    // Band integrals sum to the integral over the whole range.
    double sum = 0.0;
    for (int i = 0; i < 40; ++i) sum += planck_band_radiance(b40.lower_nm(i), b40.upper_nm(i), 1500.0);
    CHECK(rel(sum, planck_band_radiance(380.0, 780.0, 1500.0)) < 1e-9);
    // A narrow band is L_λ × width.
    CHECK(rel(planck_band_radiance(599.995, 600.005, 1500.0),
              planck_spectral_radiance(600.0, 1500.0) * 0.01e-9) < 1e-8);
}

TEST_CASE("colour types: chromaticity round trip and matrix inverse", "[colour]") {
    const XYZ d65 = xyz_from_chromaticity(colour_facts::D65_xy, 1.0);
    const Chromaticity xy = chromaticity(d65);
    CHECK(std::abs(xy.x - 0.3127) < 1e-15);
    CHECK(std::abs(xy.y - 0.3290) < 1e-15);
    const Matrix3 I = colour_facts::cat02_lms_from_xyz * colour_facts::cat02_lms_from_xyz.inverse();
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) CHECK(std::abs(I(i, j) - (i == j ? 1.0 : 0.0)) < 1e-14);
}
