// The in-memory emission baker: uniform volumes against direct integration, the
// Planckian locus, adaptation, spectral bands converging to the RGB result, auto
// adaptation, invalid temperatures, tiles and unaligned density grids.
#include "support/bake_fixtures.hpp"
#include "pyre/colour/colour_pipeline.hpp"
#include "pyre/bake/emission_baker.hpp"
#include "pyre/core/error.hpp"
#include "pyre/colour/spectrum.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include <omp.h>

using namespace pyre;
using openvdb::Coord;

namespace {
constexpr double emission_rel_tol = 2e-5;   // float grids, table < 1e-5
constexpr double locus_xy_tol = 2e-5;       // the acceptance threshold is 2e-4
constexpr double band_40_tol = 0.01;        // 40 bands of 10 nm: within 1 %

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

BakeSettings xyz_settings() {
    BakeSettings s;
    s.colour_space = "CIE-XYZ-D65";
    s.adaptation = Adaptation::parse("none");
    return s;
}
}  // namespace

TEST_CASE("bake: uniform volume holds sigma_a times the black-body XYZ", "[bake]") {
    const ColourPipeline p = ColourPipeline::embedded_default();
    const EmissionBaker baker(p, xyz_settings(), std::nullopt);
    for (float T : {800.0f, 1200.0f, 1500.0f, 1900.0f, 2500.0f, 3500.0f, 6500.0f}) {
        INFO("T = " << T << " K");
        const auto t = test::make_uniform("temperature", 12, 0.05, T);
        const auto d = test::make_uniform("density", 12, 0.05, 2.0f);
        const BakedEmission out = baker.bake(*t, d.get(), 0.75);
        REQUIRE(out.emission);
        CHECK(out.emission->activeVoxelCount() == 12 * 12 * 12);
        CHECK(out.emission->transform() == t->transform());
        const XYZ expected = (2.0 * 0.75) * blackbody_xyz(T);
        const openvdb::Vec3s e = out.emission->tree().getValue(Coord(5, 6, 7));
        CHECK(rel(e[0], expected.X) < emission_rel_tol);
        CHECK(rel(e[1], expected.Y) < emission_rel_tol);
        CHECK(rel(e[2], expected.Z) < emission_rel_tol);
        // On the Planckian locus.
        const Chromaticity xy = chromaticity({e[0], e[1], e[2]});
        const Chromaticity locus = chromaticity(blackbody_xyz(T));
        CHECK(std::abs(xy.x - locus.x) < locus_xy_tol);
        CHECK(std::abs(xy.y - locus.y) < locus_xy_tol);
        // Outside the active block: zero.
        CHECK(out.emission->tree().getValue(Coord(20, 0, 0)) == openvdb::Vec3s(0.0f));
        CHECK(out.survey.active_voxels == 12u * 12u * 12u);
    }
}

TEST_CASE("bake: adapting to the fire's own temperature gives neutral sRGB", "[bake][adapt]") {
    const ColourPipeline p = ColourPipeline::embedded_default();
    BakeSettings s;  // scene_linear = linear Rec.709
    s.adaptation = Adaptation::parse("1800");
    const EmissionBaker baker(p, s, 1800.0);
    CHECK(baker.colour_space() == "Linear Rec.709 (sRGB)");
    const auto t = test::make_uniform("temperature", 8, 0.1, 1800.0f);
    const BakedEmission out = baker.bake(*t, nullptr, 1.0);
    const openvdb::Vec3s e = out.emission->tree().getValue(Coord(1, 1, 1));
    const double Y = blackbody_xyz(1800.0).Y;  // brightness kept: sRGB (1,1,1) has Y = 1
    CHECK(rel(e[0], Y) < emission_rel_tol);
    CHECK(rel(e[1], Y) < emission_rel_tol);
    CHECK(rel(e[2], Y) < emission_rel_tol);
}

TEST_CASE("bake: brightness convention (exposure, normalisation)", "[bake]") {
    const ColourPipeline p = ColourPipeline::embedded_default();
    BakeSettings s = xyz_settings();
    s.exposure_EV = 2.0;
    s.normalise_temperature_K = 1500.0;
    const EmissionBaker baker(p, s, std::nullopt);
    CHECK(rel(baker.emission_scale(), 4.0 / blackbody_xyz(1500.0).Y) < 1e-12);
    const auto t = test::make_uniform("temperature", 8, 0.1, 1500.0f);
    const auto e = baker.bake(*t, nullptr, 1.0).emission->tree().getValue(Coord(2, 2, 2));
    CHECK(rel(e[1], 4.0) < emission_rel_tol);  // Y = 1 at 1500 K, times 2^2
    openvdb::MetaMap meta;
    baker.annotate(meta);
    CHECK(meta.metaValue<std::string>("pyre:emission_colour_space") == "CIE-XYZ-D65");
    CHECK(meta.metaValue<double>("pyre:emission_scale") == Approx(baker.emission_scale()));
    CHECK_THAT(meta.metaValue<std::string>("pyre:brightness_convention"), Catch::Contains("1500 K"));
    CHECK(meta.metaValue<std::string>("pyre:ocio_config") == "pyre built-in config");
    CHECK(meta.metaValue<std::string>("pyre:adaptation") == "none");
    CHECK(meta.metaValue<double>("pyre:temperature_cutoff_K") == 500.0);
}

TEST_CASE("bake: spectral bands converge to the RGB result", "[bake][bands]") {
    const ColourPipeline p = ColourPipeline::embedded_default();
    const Matrix3 srgb = p.rgb_from_xyz("scene_linear", std::nullopt).matrix;
    const float T = 1200.0f;
    const auto t = test::make_uniform("temperature", 8, 0.1, T);
    BakeSettings s;
    s.adaptation = Adaptation::parse("none");
    double previous = 1e9;
    for (int n : {8, 16, 40, 80}) {
        s.bands = n;
        const EmissionBaker baker(p, s, std::nullopt);
        const BakedEmission out = baker.bake(*t, nullptr, 1.0);
        REQUIRE(out.bands.size() == size_t(n));
        const auto names = baker.bands().grid_names();
        std::vector<double> B;
        for (int b = 0; b < n; ++b) {
            CHECK(out.bands[size_t(b)]->getName() == names[size_t(b)]);
            const double v = out.bands[size_t(b)]->tree().getValue(Coord(3, 3, 3));
            // Each band holds ∫_band σa L_λ dλ.
            CHECK(rel(v, planck_band_radiance(baker.bands().lower_nm(b), baker.bands().upper_nm(b), T)) <
                  emission_rel_tol);
            B.push_back(v);
        }
        const XYZ from_bands = baker.bands().xyz_from_band_integrals(B);
        const auto rgb_bands = srgb.apply({from_bands.X, from_bands.Y, from_bands.Z});
        const openvdb::Vec3s e = out.emission->tree().getValue(Coord(3, 3, 3));
        // Error per channel relative to the largest channel (B is slightly negative at 1200 K).
        const double scale = std::max({std::abs(e[0]), std::abs(e[1]), std::abs(e[2])});
        double worst = 0.0;
        for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(rgb_bands[size_t(c)] - double(e[c])) / double(scale));
        const double green = std::abs(rgb_bands[1] - double(e[1])) / std::abs(double(e[1]));
        WARN(n << " bands at 1200 K: max |dRGB| / max RGB = " << worst << ", green relative " << green);
        CHECK(worst < previous);
        previous = worst;
        if (n == 40) CHECK(worst <= band_40_tol);
        if (n == 40) CHECK(green <= band_40_tol);
    }
}

TEST_CASE("auto adaptation: the emission-weighted temperature", "[bake][adapt]") {
    // Half the block at 1200 K, half at 2000 K, density 1: weights σa·Y(T).
    const auto t = test::make_block("temperature", 8, 0.1,
                                    [](int i, int, int) { return i < 4 ? 1200.0f : 2000.0f; });
    const TemperatureSurvey s = survey_temperature(*t, nullptr, 1.0, 1.0);
    CHECK(s.active_voxels == 512u);
    const double w1 = blackbody_xyz(1200.0).Y, w2 = blackbody_xyz(2000.0).Y;
    const double expected = (w1 * 1200.0 + w2 * 2000.0) / (w1 + w2);
    REQUIRE(auto_adapting_temperature_K(s));
    CHECK(rel(*auto_adapting_temperature_K(s), expected) < 1e-4);
    // Uniform volume: exactly its temperature; a cold volume: nothing to adapt to.
    const auto u = test::make_uniform("temperature", 4, 0.1, 1700.0f);
    CHECK(rel(*auto_adapting_temperature_K(survey_temperature(*u, nullptr, 1.0, 1.0)), 1700.0) < 1e-6);
    const auto cold = test::make_uniform("temperature", 4, 0.1, 300.0f);
    CHECK_FALSE(auto_adapting_temperature_K(survey_temperature(*cold, nullptr, 1.0, 1.0)));
    // Sequences add surveys: the mean over both frames.
    TemperatureSurvey both = survey_temperature(*t, nullptr, 1.0, 1.0);
    both += survey_temperature(*u, nullptr, 1.0, 1.0);
    CHECK(both.active_voxels == 512u + 64u);
}

TEST_CASE("bake: NaN, Inf and negative temperatures are counted", "[bake][errors]") {
    const ColourPipeline p = ColourPipeline::embedded_default();
    auto t = test::make_uniform("temperature", 8, 0.1, 1500.0f);
    t->tree().setValue(Coord(0, 0, 0), std::numeric_limits<float>::quiet_NaN());
    t->tree().setValue(Coord(1, 0, 0), std::numeric_limits<float>::infinity());
    t->tree().setValue(Coord(2, 0, 0), -5.0f);
    t->tree().setValue(Coord(3, 0, 0), -7.0f);
    BakeSettings s = xyz_settings();
    try {
        EmissionBaker(p, s, std::nullopt).bake(*t, nullptr, 1.0, "frame.vdb");
        FAIL("no error");
    } catch (const Error& e) {
        CHECK(e.kind() == ErrorKind::Numerical);
        CHECK_THAT(e.what(), Catch::Contains("frame.vdb") && Catch::Contains("1 NaN, 1 Inf, 2 negative"));
    }
    s.invalid_temperatures = InvalidTemperaturePolicy::Zero;
    const BakedEmission out = EmissionBaker(p, s, std::nullopt).bake(*t, nullptr, 1.0);
    CHECK(out.survey.invalid_count() == 4u);
    CHECK(out.emission->tree().getValue(Coord(0, 0, 0)) == openvdb::Vec3s(0.0f));
    CHECK(out.emission->tree().getValue(Coord(2, 0, 0)) == openvdb::Vec3s(0.0f));
    CHECK(out.emission->tree().getValue(Coord(5, 5, 5))[1] > 0.0f);
    const TemperatureSurvey sv = survey_temperature(*t, nullptr, 1.0, 1.0);
    CHECK(sv.nan_count == 1u);
    CHECK(sv.inf_count == 1u);
    CHECK(sv.negative_count == 2u);
}

TEST_CASE("bake: active tiles, scaled temperatures and unaligned density", "[bake]") {
    const ColourPipeline p = ColourPipeline::embedded_default();
    BakeSettings s = xyz_settings();
    s.temperature_scale = 1000.0;  // Blender's 0-1 = 0-1000 K
    const EmissionBaker baker(p, s, std::nullopt);
    // A 16³ active tile at 1.6 (1600 K) plus leaf voxels.
    auto t = openvdb::FloatGrid::create(0.0f);
    t->setName("temperature");
    t->setTransform(openvdb::math::Transform::createLinearTransform(0.1));
    t->tree().fill(openvdb::CoordBBox(Coord(0), Coord(15)), 1.6f, true);
    t->tree().setValueOn(Coord(40, 40, 40), 1.6f);
    REQUIRE(t->tree().activeTileCount() > 0);
    // Density on a grid twice as coarse, uniform 3.
    auto d = openvdb::FloatGrid::create(0.0f);
    d->setName("density");
    d->setTransform(openvdb::math::Transform::createLinearTransform(0.2));
    d->tree().fill(openvdb::CoordBBox(Coord(-4), Coord(30)), 3.0f, true);
    const BakedEmission out = baker.bake(*t, d.get(), 1.0);
    CHECK(out.emission->activeVoxelCount() == t->activeVoxelCount());
    CHECK(out.emission->tree().activeTileCount() == 0);
    const XYZ expected = 3.0 * blackbody_xyz(1600.0);
    for (const Coord c : {Coord(0, 0, 0), Coord(7, 9, 15), Coord(40, 40, 40)}) {
        const openvdb::Vec3s e = out.emission->tree().getValue(c);
        CHECK(rel(e[1], expected.Y) < emission_rel_tol);
    }
}

TEST_CASE("bake settings: bad values are named", "[bake][errors]") {
    const ColourPipeline p = ColourPipeline::embedded_default();
    CHECK_THROWS_WITH(Adaptation::parse("warm"), Catch::Contains("BakeSettings::adaptation: 'warm'") &&
                                                  !Catch::Contains("--"));
    CHECK_THROWS_WITH(Adaptation::parse("100"), Catch::Contains("outside"));
    CHECK(Adaptation::parse("2500").temperature_K == 2500.0);
    BakeSettings s;
    s.colour_space = "NoSuchSpace";
    CHECK_THROWS_WITH(EmissionBaker(p, s, std::nullopt), Catch::Contains("NoSuchSpace") && Catch::Contains("ACEScg"));
    s = BakeSettings{};
    s.bands = 1000;
    CHECK_THROWS_WITH(EmissionBaker(p, s, std::nullopt), Catch::StartsWith("BakeSettings::bands: must be 0-400"));
}

TEST_CASE("auto adaptation: the survey's sums are the same bits whatever the thread count", "[bake][adapt]") {
    // Many leaves of varied temperatures, so that dynamic scheduling hands them out
    // differently from run to run: the sums are taken per leaf, then in leaf order.
    const auto t = test::make_block("temperature", 96, 0.01, [](int i, int j, int k) {
        return 900.0f + 13.7f * float((i * 31 + j * 17 + k * 7) % 101);
    });
    const int threads = omp_get_max_threads();
    omp_set_num_threads(1);
    const TemperatureSurvey one = survey_temperature(*t, nullptr, 1.0, 1.0);
    omp_set_num_threads(std::max(2, threads));
    for (int run = 0; run < 4; ++run) {
        const TemperatureSurvey many = survey_temperature(*t, nullptr, 1.0, 1.0);
        CHECK(many.weight_sum == one.weight_sum);
        CHECK(many.weighted_temperature_sum == one.weighted_temperature_sum);
    }
    omp_set_num_threads(threads);
}
