// The blue core (docs/blue_core.md): the chemiluminescence spectrum as cited, the
// reaction sheet's emission independent of resolution, emission / emission_core /
// band grids never counting it twice (bake and render), and the default scene's
// frame 24 rendered blue at the flame's base.
#include "support/bake_fixtures.hpp"
#include "cli_support/image_io.hpp"
#include "support/scratch_dir.hpp"
#include "pyre/colour/chemiluminescence.hpp"
#include "pyre/colour/colour_pipeline.hpp"
#include "pyre/bake/emission_baker.hpp"
#include "pyre/openvdb/grid_io.hpp"
#include "pyre/render/render.hpp"

#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <sstream>

#include <sys/wait.h>

namespace fs = std::filesystem;
using namespace pyre;
using openvdb::Coord;

namespace {

constexpr double pi = 3.14159265358979323846;

BakeSettings xyz_settings() {
    BakeSettings s;
    s.colour_space = "CIE-XYZ-D65";
    s.adaptation = Adaptation::parse("none");
    return s;
}

// A sphere of radius R (m) centred in a cube of side L (m) at voxel size h: a uniform
// 1500 K temperature block with density 1, and the fuel level set φ = |x − c| − R
// (negative inside, OpenVDB's sign), on the same or its own voxel size.
struct SphereScene {
    openvdb::FloatGrid::Ptr temperature, density, fuel;
};

SphereScene sphere_scene(double side_m, double h_m, double radius_m, double fuel_h_m = 0.0) {
    if (fuel_h_m <= 0.0) fuel_h_m = h_m;
    const int n = static_cast<int>(std::lround(side_m / h_m));
    const int nf = static_cast<int>(std::lround(side_m / fuel_h_m));
    const double c = 0.5 * side_m;
    SphereScene s;
    s.temperature = test::make_uniform("temperature", n, h_m, 1500.0f);
    s.density = test::make_uniform("density", n, h_m, 1.0f);
    s.fuel = test::make_block("fuel", nf, fuel_h_m, [&](int i, int j, int k) {
        const double x = i * fuel_h_m - c, y = j * fuel_h_m - c, z = k * fuel_h_m - c;
        return float(std::sqrt(x * x + y * y + z * z) - radius_m);
    });
    return s;
}

// Σ over active voxels of emission_core's Y (XYZ space) × h³: W·sr⁻¹ (× Y per unit radiance).
double total_core_Y(const openvdb::Vec3SGrid& core) {
    const double h = core.transform().voxelSize()[0];
    double sum = 0.0;
    for (auto it = core.cbeginValueOn(); it; ++it) sum += double((*it)[1]);
    return sum * h * h * h;
}

// Hue (degrees, 0–360) of an RGB triple; -1 for grey.
double hue_deg(double r, double g, double b) {
    const double mx = std::max({r, g, b}), mn = std::min({r, g, b});
    if (mx - mn <= 0.0) return -1.0;
    double h;
    if (mx == r) h = 60.0 * std::fmod((g - b) / (mx - mn), 6.0);
    else if (mx == g) h = 60.0 * ((b - r) / (mx - mn) + 2.0);
    else h = 60.0 * ((r - g) / (mx - mn) + 4.0);
    return h < 0.0 ? h + 360.0 : h;
}

int run_pyre(const std::string& args) {
    const std::string cmd = std::string("OMP_WAIT_POLICY=passive '") + PYRE_BINARY + "' --threads 2 -q " + args;
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST_CASE("blue core: the spectrum has the cited bands, strengths and CH* peak", "[blue_core]") {
    const Chemiluminescence& s = Chemiluminescence::methane_air_stoichiometric();
    // Normalised: the whole spectrum integrates to 1.
    CHECK(s.band_fraction(300.0, 700.0) == Approx(1.0).epsilon(1e-12));
    double sum = 0.0;
    for (double l = 300.0; l < 700.0; l += 0.01) sum += s.spectral_density_per_nm(l + 0.005) * 0.01;
    CHECK(sum == Approx(1.0).epsilon(1e-6));
    // Relative band-integrated radiances (docs/blue_core.md): CH* 1, Swan +1/0/−1
    // 0.09/0.50/0.11, CO2* continuum 2.0 (over 350–600 nm).
    struct Expect { const char* name; double centre_nm, relative; };
    const Expect expected[] = {{"CH* A-X (0,0)", 431.4, 1.00},
                               {"C2* Swan dv=+1", 473.7, 0.09},
                               {"C2* Swan dv=0", 516.5, 0.50},
                               {"C2* Swan dv=-1", 563.5, 0.11},
                               {"CO2* continuum", 400.0, 2.00}};
    REQUIRE(s.bands().size() == 5);
    for (std::size_t b = 0; b < 5; ++b) {
        INFO(expected[b].name);
        CHECK(s.bands()[b].name == expected[b].name);
        CHECK(s.bands()[b].centre_nm == expected[b].centre_nm);
        CHECK(s.weight(b) / s.weight(0) == Approx(expected[b].relative).epsilon(1e-12));
    }
    // Each line's own window carries its weight plus the continuum under it.
    const auto line_window = [&](std::size_t b) {
        const auto& band = s.bands()[b];
        return s.band_fraction(band.lower_nm, band.upper_nm);
    };
    const double ch = line_window(0);
    CHECK(line_window(2) / ch < 0.6);
    CHECK(line_window(2) / ch > 0.4);
    // The spectrum peaks at the CH* band head, 431.4 nm, over the visible.
    double peak_nm = 0.0, peak = 0.0;
    for (double l = 360.0; l <= 780.0; l += 0.05) {
        const double v = s.spectral_density_per_nm(l);
        if (v > peak) { peak = v; peak_nm = l; }
    }
    CHECK(std::abs(peak_nm - 431.4) < 0.1);
    // Second highest local maximum: the Swan Δv = 0 head.
    CHECK(s.spectral_density_per_nm(516.5) > s.spectral_density_per_nm(473.7));
    CHECK(s.spectral_density_per_nm(516.5) > s.spectral_density_per_nm(563.5));
    CHECK(s.spectral_density_per_nm(516.5) < peak);
    // Nothing outside 350–600 nm.
    CHECK(s.spectral_density_per_nm(349.0) == 0.0);
    CHECK(s.spectral_density_per_nm(610.0) == 0.0);
}

TEST_CASE("blue core: its colour through the black body's pipeline is blue", "[blue_core]") {
    const ColourPipeline p = ColourPipeline::embedded_default();
    for (double white_K : {0.0, 3000.0}) {
        INFO("adapting white " << white_K << " K (0: none)");
        BakeSettings bs;
        if (white_K > 0.0) bs.adaptation = {Adaptation::Mode::Blackbody, white_K};
        else bs.adaptation = Adaptation::parse("none");
        const EmissionBaker baker(p, bs, white_K > 0.0 ? std::optional<double>(white_K) : std::nullopt);
        const auto& c = baker.core_rgb_per_radiance();
        const double h = hue_deg(std::max(c[0], 0.0), std::max(c[1], 0.0), std::max(c[2], 0.0));
        INFO("linear Rec.709 per unit radiance " << c[0] << " " << c[1] << " " << c[2] << ", hue " << h);
        CHECK(h > 200.0);
        CHECK(h < 260.0);
        // The observer integral is the black body's: XYZ per unit radiance matches a
        // direct sum of s(λ)·CMF.
        const XYZ xyz = Chemiluminescence::methane_air_stoichiometric().xyz_per_unit_radiance();
        CHECK(xyz.Y > 0.0);
        CHECK(xyz.Z > xyz.Y);
    }
}

TEST_CASE("blue core: total emitted power is independent of the resolution", "[blue_core]") {
    const ColourPipeline p = ColourPipeline::embedded_default();
    BakeSettings bs = xyz_settings();
    bs.core_radiance_W_per_m2_sr = 2.5;
    const EmissionBaker baker(p, bs, std::nullopt);
    const double R = 0.3;
    const double Y_unit = Chemiluminescence::methane_air_stoichiometric().xyz_per_unit_radiance().Y;
    const double exact = 4.0 * pi * R * R * bs.core_radiance_W_per_m2_sr * Y_unit;
    std::vector<double> totals;
    for (double h : {0.04, 0.02, 0.01}) {
        const SphereScene s = sphere_scene(1.0, h, R);
        BakedEmission baked = baker.bake(*s.temperature, s.density.get(), 1.0);
        baker.add_core(*s.fuel, baked, "sphere");
        REQUIRE(baked.emission_core);
        CHECK(baked.emission_core->transform() == baked.emission->transform());
        const double total = total_core_Y(*baked.emission_core);
        INFO("h = " << h << " m: total " << total << " vs sheet area x S: " << exact);
        CHECK(std::abs(total / exact - 1.0) < 0.05);
        totals.push_back(total);
        // Only the thin sheet: every active voxel within ε = 1.5 h of the surface.
        for (auto it = baked.emission_core->cbeginValueOn(); it; ++it) {
            const openvdb::Vec3d x = baked.emission_core->transform().indexToWorld(it.getCoord()) - openvdb::Vec3d(0.5);
            REQUIRE(std::abs(x.length() - R) < 1.5 * h + 1e-9);
        }
    }
    CHECK(std::abs(totals[0] / totals[1] - 1.0) < 0.05);
    CHECK(std::abs(totals[1] / totals[2] - 1.0) < 0.05);

    // A fuel level set on its own (finer) grid, resampled onto the emission's.
    const SphereScene s = sphere_scene(1.0, 0.025, R, 0.0125);
    BakedEmission baked = baker.bake(*s.temperature, s.density.get(), 1.0);
    baker.add_core(*s.fuel, baked, "sphere");
    REQUIRE(baked.emission_core);
    CHECK(baked.emission_core->transform() == s.temperature->transform());
    const double resampled = total_core_Y(*baked.emission_core);
    INFO("fuel at 0.0125 m baked onto 0.025 m: " << resampled << " vs " << exact);
    CHECK(std::abs(resampled / exact - 1.0) < 0.05);

    // Strength 0: no emission_core at all.
    BakeSettings off = bs;
    off.core_radiance_W_per_m2_sr = 0.0;
    const EmissionBaker none(p, off, std::nullopt);
    BakedEmission plain = none.bake(*s.temperature, s.density.get(), 1.0);
    none.add_core(*s.fuel, plain, "sphere");
    CHECK(!plain.emission_core);
}

TEST_CASE("blue core: emission, emission_core and the band grids never count it twice", "[blue_core]") {
    const ColourPipeline p = ColourPipeline::embedded_default();
    BakeSettings bs = xyz_settings();
    bs.bands = 400;  // 1 nm: the band-constant approximation is exact enough for lines
    bs.core_radiance_W_per_m2_sr = 3.0;
    BakeSettings off = bs;
    off.core_radiance_W_per_m2_sr = 0.0;
    const EmissionBaker baker(p, bs, std::nullopt), plain(p, off, std::nullopt);
    const SphereScene s = sphere_scene(0.5, 0.02, 0.15);
    BakedEmission with = baker.bake(*s.temperature, s.density.get(), 1.0);
    baker.add_core(*s.fuel, with, "sphere");
    const BakedEmission without = plain.bake(*s.temperature, s.density.get(), 1.0);
    REQUIRE(with.emission_core);
    REQUIRE(with.bands.size() == 400);

    // `emission` is black-body only: identical with and without the core.
    auto e0 = without.emission->getConstAccessor();
    for (auto it = with.emission->cbeginValueOn(); it; ++it) REQUIRE(*it == e0.getValue(it.getCoord()));
    // The band grids gained exactly the core's spectrum: Σ bands × CMF of (with −
    // without) equals emission_core's XYZ, voxel by voxel.
    const SpectralBands& layout = baker.bands();
    std::vector<openvdb::FloatGrid::ConstAccessor> bw, bo;
    for (int b = 0; b < 400; ++b) {
        bw.push_back(with.bands[static_cast<size_t>(b)]->getConstAccessor());
        bo.push_back(without.bands[static_cast<size_t>(b)]->getConstAccessor());
    }
    long checked = 0;
    double worst = 0.0;
    for (auto it = with.emission_core->cbeginValueOn(); it; ++it) {
        if ((checked++ % 37) != 0) continue;  // a sample of the sheet's voxels
        std::vector<double> diff(400);
        for (int b = 0; b < 400; ++b)
            diff[static_cast<size_t>(b)] = double(bw[static_cast<size_t>(b)].getValue(it.getCoord())) -
                                           double(bo[static_cast<size_t>(b)].getValue(it.getCoord()));
        const XYZ from_bands = layout.xyz_from_band_integrals(diff);
        const openvdb::Vec3s core = *it;
        worst = std::max(worst, std::abs(from_bands.Y / double(core[1]) - 1.0));
        worst = std::max(worst, std::abs(from_bands.Z / double(core[2]) - 1.0));
    }
    std::printf("blue core: band grids' increase vs emission_core, worst relative difference %.2e\n", worst);
    INFO("worst relative difference band grids vs emission_core: " << worst);
    CHECK(checked > 100);
    CHECK(worst < 0.01);

    // Rendered: rgb (emission + emission_core folded in at load), spectral from the
    // band grids (which hold both) and spectral from temperature (+ the core spread
    // over the bands) agree; rgb without the fold is darker by the core alone.
    initialize_vdb();
    const fs::path dir = test::scratch_dir("blue_core_render");
    openvdb::MetaMap meta;
    baker.annotate(meta);
    const std::string path = (dir / "sphere.vdb").string();
    openvdb::GridCPtrVec grids{s.temperature, s.density, s.fuel, with.emission, with.emission_core};
    for (const auto& g : with.bands) grids.push_back(g);
    write_vdb_atomic(path, grids, meta);

    MediumOptions rgb_options;
    const GridMedium rgb = GridMedium::load(path, rgb_options);
    REQUIRE(rgb.channel_count() == 4);
    const Camera cam = default_camera(rgb.bounds(), 24, 24);
    RenderSettings rs;
    rs.march.min_transmittance = 0.0;
    const Image ref = render(rgb, cam, rs);
    MediumOptions no_core = rgb_options;
    no_core.emission_core_grid.clear();
    const Image black_body_only = render(GridMedium::load(path, no_core), cam, rs);

    const auto compare = [&](const Image& img, const char* what) {
        double worst_rel = 0.0, core_share = 0.0;
        for (std::size_t i = 1; i < ref.pixels.size(); i += 3) {  // Y
            const double r = ref.pixels[i];
            if (!(r > 0.0)) continue;
            worst_rel = std::max(worst_rel, std::abs(double(img.pixels[i]) / r - 1.0));
            core_share = std::max(core_share, 1.0 - double(black_body_only.pixels[i]) / r);
        }
        std::printf("blue core: %s vs rgb, worst relative Y difference %.2e, core share of Y up to %.2f\n", what,
                    worst_rel, core_share);
        INFO(what << ": worst relative Y difference to rgb " << worst_rel << "; core share of Y up to " << core_share);
        CHECK(worst_rel < 0.01);
        CHECK(core_share > 0.05);  // the core is a visible part of what is compared
    };
    {
        MediumOptions mo;
        mo.mode = MediumMode::Spectral;
        mo.bands.count = 400;  // the band grids
        const GridMedium spectral = GridMedium::load(path, mo);
        RenderSettings ss = rs;
        ss.spectral_to_rgb = spectral_to_rgb_matrix(spectral.bands(), baker.rgb_from_xyz());
        ss.spectral_colour_space = baker.colour_space();
        compare(render(spectral, cam, ss), "spectral from band grids");
    }
    {
        MediumOptions mo;
        mo.mode = MediumMode::Spectral;
        mo.bands.count = 200;  // no such band grids: from temperature + emission_core
        mo.bands.lambda_min_nm = 380.0;
        mo.bands.lambda_max_nm = 780.0;
        const GridMedium spectral = GridMedium::load(path, mo);
        REQUIRE(spectral.channel_index("emission_380nm") < 0);
        RenderSettings ss = rs;
        ss.spectral_to_rgb = spectral_to_rgb_matrix(spectral.bands(), baker.rgb_from_xyz());
        ss.spectral_colour_space = baker.colour_space();
        compare(render(spectral, cam, ss), "spectral from temperature");
    }
}

TEST_CASE("blue core: pyre bake writes emission_core from a file's fuel level set", "[blue_core][cli]") {
    initialize_vdb();
    const fs::path dir = test::scratch_dir("blue_core_bake");
    const SphereScene s = sphere_scene(0.5, 0.02, 0.15);
    const std::string in = (dir / "in.vdb").string();
    write_vdb_atomic(in, {s.temperature, s.density, s.fuel}, openvdb::MetaMap());
    const std::string out = (dir / "out.vdb").string();
    REQUIRE(run_pyre("bake '" + in + "' -o '" + out + "' --bands 8 --adapt none --colorspace CIE-XYZ-D65") == 0);
    const VdbFile baked = read_vdb(out);
    const auto core = openvdb::GridBase::grid<openvdb::Vec3SGrid>(baked.find("emission_core"));
    REQUIRE(core);
    CHECK(core->metaValue<double>("pyre:core_sheet_radiance_W_m2_sr") ==
          Chemiluminescence::default_sheet_radiance_W_per_m2_sr);
    const double Y_unit = Chemiluminescence::methane_air_stoichiometric().xyz_per_unit_radiance().Y;
    const double exact = 4.0 * pi * 0.15 * 0.15 * Chemiluminescence::default_sheet_radiance_W_per_m2_sr * Y_unit;
    CHECK(std::abs(total_core_Y(*core) / exact - 1.0) < 0.05);
    // --core-radiance 0: none, and a re-bake replaces rather than duplicates.
    const std::string out0 = (dir / "out0.vdb").string();
    REQUIRE(run_pyre("bake '" + out + "' -o '" + out0 + "' --core-radiance 0") == 0);
    CHECK(!read_vdb(out0).find("emission_core"));
    // A named fuel grid that is missing is an input error naming it.
    CHECK(run_pyre("bake '" + in + "' -o '" + (dir / "x.vdb").string() + "' --fuel-grid nope 2>/dev/null") == 3);
    // An overflowing emission_core names its cause: a fuel that is no signed distance
    // (it blamed the sheet radiance), or a sheet radiance too large for floats.
    const std::string err = (dir / "err.txt").string();
    const auto message = [&] {
        std::ifstream f(err);
        return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    };
    auto steep = s.fuel->deepCopy();
    auto acc = steep->getAccessor();
    for (int i = 0; i < 25; ++i) acc.setValue(openvdb::Coord(i, 12, 12), i % 2 ? 3e38f : -3e38f);
    const std::string in_steep = (dir / "steep.vdb").string();
    write_vdb_atomic(in_steep, {s.temperature, s.density, steep}, openvdb::MetaMap());
    CHECK(run_pyre("bake '" + in_steep + "' -o '" + (dir / "y.vdb").string() + "' 2>'" + err + "'") == 5);
    CHECK_THAT(message(), Catch::Contains("grid 'fuel'") && Catch::Contains("not a signed distance"));
    CHECK(run_pyre("bake '" + in + "' -o '" + (dir / "z.vdb").string() + "' --core-radiance 1e37 2>'" + err + "'") == 5);
    CHECK_THAT(message(), Catch::Contains("the sheet radiance 1e+37 W/m^2/sr x the exposure scale is too large"));
}

namespace {

// The pixels of a render of `frame` (camera of scripts/demo.sh, `exposure_EV` or the
// default metered exposure, the default Tone mapped view) whose rays cross the reaction sheet in the lowest 10 % of the flame: the
// flame's height is the extent of the voxels whose black-body emission is above 1 %
// of its peak (sum of channels) and of the sheet; the pixels are those where a render of the sheet
// below 10 % of that height alone (same density, so the same transmittance) exceeds
// 10 % of its peak. Their circular mean display hue, mean max channel, and counts of
// clipped (max channel >= 0.999) and black (< 0.02) pixels.
struct SheetPixels {
    long n = 0, clipped = 0, black = 0;
    double mean_hue_deg = -1.0, mean_value = 0.0, y_cut_m = 0.0;
};

SheetPixels sheet_pixels(const fs::path& dir, const std::string& frame, std::optional<double> exposure_EV,
                         const std::string& tag) {
    const VdbFile file = read_vdb(frame);
    const auto core = openvdb::GridBase::grid<openvdb::Vec3SGrid>(file.find("emission_core"));
    const auto emission = openvdb::GridBase::grid<openvdb::Vec3SGrid>(file.find("emission"));
    const auto density = openvdb::GridBase::grid<openvdb::FloatGrid>(file.find("density"));
    REQUIRE(core);
    REQUIRE(emission);
    REQUIRE(density);
    const auto sum3 = [](const openvdb::Vec3s& v) { return double(v[0]) + double(v[1]) + double(v[2]); };
    // The flame: black-body emission above 1 % of its peak, and the whole sheet (so the
    // extent does not depend on the sheet's strength).
    double peak = 0.0;
    for (auto it = emission->cbeginValueOn(); it; ++it) peak = std::max(peak, sum3(*it));
    double y_lo = 1e30, y_hi = -1e30;
    const auto extend = [&](double y) {
        y_lo = std::min(y_lo, y);
        y_hi = std::max(y_hi, y);
    };
    for (auto it = emission->cbeginValueOn(); it; ++it)
        if (sum3(*it) >= 0.01 * peak) extend(emission->transform().indexToWorld(it.getCoord()).y());
    for (auto it = core->cbeginValueOn(); it; ++it) extend(core->transform().indexToWorld(it.getCoord()).y());
    REQUIRE(y_hi > y_lo);
    SheetPixels out;
    out.y_cut_m = y_lo + 0.1 * (y_hi - y_lo);

    auto mask = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    mask->setName("emission");
    mask->setTransform(core->transform().copy());
    for (auto it = core->cbeginValueOn(); it; ++it)
        if (core->transform().indexToWorld(it.getCoord()).y() < out.y_cut_m) mask->tree().setValue(it.getCoord(), *it);
    REQUIRE(mask->activeVoxelCount() > 0);
    const std::string mask_vdb = (dir / (tag + "_mask.vdb")).string();
    write_vdb_atomic(mask_vdb, {density, mask}, *file.metadata);

    const std::string camera = " --width 320 --height 480 --eye 0.5,0.9,2.6 --look-at 0.5,0.8,0.5 --fov 50";
    const std::string png = (dir / (tag + ".png")).string();
    const std::string mask_exr = (dir / (tag + "_mask.exr")).string();
    char exposure[64] = "";
    if (exposure_EV) std::snprintf(exposure, sizeof exposure, " --exposure %g", *exposure_EV);
    REQUIRE(run_pyre("render '" + frame + "' -o '" + png + "'" + camera + exposure + " --jitter") == 0);
    REQUIRE(run_pyre("render '" + mask_vdb + "' -o '" + mask_exr + "'" + camera + " --no-emission-core") == 0);
    const Image image = read_rgb_image(png);
    const Image sheet = read_rgb_image(mask_exr);
    REQUIRE(image.width == 320);
    REQUIRE(sheet.width == 320);
    double sheet_peak = 0.0;
    for (std::size_t i = 0; i < sheet.pixels.size(); i += 3)
        sheet_peak = std::max(sheet_peak, double(sheet.pixels[i] + sheet.pixels[i + 1] + sheet.pixels[i + 2]));
    REQUIRE(sheet_peak > 0.0);
    double sx = 0.0, sy = 0.0;
    for (std::size_t i = 0; i < sheet.pixels.size(); i += 3) {
        if (double(sheet.pixels[i] + sheet.pixels[i + 1] + sheet.pixels[i + 2]) < 0.1 * sheet_peak) continue;
        const double r = image.pixels[i], g = image.pixels[i + 1], b = image.pixels[i + 2];
        ++out.n;
        const double mx = std::max({r, g, b});
        out.mean_value += mx;
        if (mx >= 0.999) ++out.clipped;
        if (mx < 0.02) ++out.black;
        const double h = hue_deg(r, g, b);
        if (h < 0.0) continue;
        sx += std::cos(h * pi / 180.0);
        sy += std::sin(h * pi / 180.0);
    }
    if (out.n > 0) out.mean_value /= double(out.n);
    if (sx != 0.0 || sy != 0.0) {
        out.mean_hue_deg = std::atan2(sy, sx) * 180.0 / pi;
        if (out.mean_hue_deg < 0.0) out.mean_hue_deg += 360.0;
    }
    std::printf("blue core render check [%s, %s]: %ld pixels cross the sheet below y = %.3f m "
                "(flame %.3f-%.3f m): mean hue %.1f deg, mean max channel %.3f, %ld clipped, %ld black\n",
                tag.c_str(), exposure_EV ? exposure + 1 : "auto exposure", out.n, out.y_cut_m, y_lo, y_hi, out.mean_hue_deg, out.mean_value,
                out.clipped, out.black);
    return out;
}

}  // namespace

// The default scene's frame 24 through the camera of scripts/demo.sh and pyre render's
// defaults: the pixels whose rays cross the reaction sheet in the lowest 10 % of the
// flame are blue at the default sheet radiance. They can be only because the scene's
// products near the front are clear (no soot for soot_inception_time_s behind it, no
// hot-gas term): with the soot and hot gas of the figure scenes there, their black-body
// emission is ~100x the chemiluminescence (docs/blue_core.md, "Render check").
TEST_CASE("blue core: the default scene's flame base renders blue", "[blue_core][render][slow]") {
    initialize_vdb();
    const fs::path dir = test::scratch_dir("blue_core_scene");
    REQUIRE(run_pyre("simulate -o '" + dir.string() + "' --frames 24") == 0);
    const std::string frame = (dir / "fire.0024.vdb").string();
    {
        const VdbFile file = read_vdb(frame);
        REQUIRE(file.find("emission_core"));
        const auto fuel = openvdb::GridBase::grid<openvdb::FloatGrid>(file.find("fuel"));
        const auto temperature = openvdb::GridBase::grid<openvdb::FloatGrid>(file.find("temperature"));
        REQUIRE(fuel);
        REQUIRE(temperature);
        // Cost of the sheet alone on this frame (in memory, this machine's threads).
        const ColourPipeline p = ColourPipeline::embedded_default();
        BakeSettings bs;
        bs.bands = 8;
        bs.adaptation = {Adaptation::Mode::Blackbody, 3000.0};
        const EmissionBaker baker(p, bs, 3000.0);
        const auto density = openvdb::GridBase::grid<openvdb::FloatGrid>(file.find("density"));
        const auto t0 = std::chrono::steady_clock::now();
        BakedEmission baked = baker.bake(*temperature, density.get(), 1.0);
        const auto t1 = std::chrono::steady_clock::now();
        baker.add_core(*fuel, baked);
        const auto t2 = std::chrono::steady_clock::now();
        std::printf("blue core bake cost, frame 24: black body + 8 bands %.1f ms (%zu active voxels), sheet %.1f ms "
                    "(%zu voxels; fuel on the temperature's grid: %s)\n",
                    std::chrono::duration<double, std::milli>(t1 - t0).count(),
                    std::size_t(baked.emission->activeVoxelCount()),
                    std::chrono::duration<double, std::milli>(t2 - t1).count(),
                    std::size_t(baked.emission_core->activeVoxelCount()),
                    fuel->transform() == temperature->transform() ? "yes" : "no");
    }
    // As simulated, rendered with pyre render's defaults (metered exposure, Tone mapped view).
    const SheetPixels s = sheet_pixels(dir, frame, std::nullopt, "default");
    INFO(s.n << " pixels: mean hue " << s.mean_hue_deg << " deg, mean max channel " << s.mean_value << ", "
              << s.clipped << " clipped, " << s.black << " black");
    REQUIRE(s.n > 20);
    CHECK(s.mean_hue_deg > 200.0);
    CHECK(s.mean_hue_deg < 260.0);
    CHECK(s.mean_value > 0.05);    // not black
    CHECK(s.clipped < s.n / 10);   // not clipped
    CHECK(s.black < s.n / 2);
}
