// Spectral mode: with wavelength-independent σa, the per-band marcher converges to the
// rgb render of the baked emission as the number of bands grows.
#include "support/scratch_dir.hpp"
#include "pyre/colour/colour_pipeline.hpp"
#include "pyre/bake/emission_baker.hpp"
#include "pyre/openvdb/grid_io.hpp"
#include "pyre/render/render.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>

namespace fs = std::filesystem;
using namespace pyre;

namespace {
// Mean relative difference over pixels brighter than 1 % of the peak (luminance-ish sum).
double mean_rel(const Image& a, const Image& ref) {
    double peak = 0.0;
    for (std::size_t p = 0; p < ref.pixels.size(); p += 3)
        peak = std::max(peak, double(ref.pixels[p]) + double(ref.pixels[p + 1]) + double(ref.pixels[p + 2]));
    double sum = 0.0;
    long n = 0;
    for (std::size_t p = 0; p < ref.pixels.size(); p += 3) {
        const double s = double(ref.pixels[p]) + double(ref.pixels[p + 1]) + double(ref.pixels[p + 2]);
        if (s < 0.01 * peak) continue;
        for (int c = 0; c < 3; ++c)
            sum += std::abs(double(a.pixels[p + c]) - double(ref.pixels[p + c])) / (s / 3.0);
        n += 3;
    }
    return sum / n;
}
}  // namespace

TEST_CASE("spectral mode converges to the rgb render as bands are added", "[render][spectral]") {
    initialize_vdb();
    const fs::path dir = pyre::test::scratch_dir("render_spectral");
    // A flame-like blob: 900–2100 K, density 0–6.
    auto temperature = openvdb::FloatGrid::create(0.0f);
    temperature->setName("temperature");
    auto density = openvdb::FloatGrid::create(0.0f);
    density->setName("density");
    const auto xform = openvdb::math::Transform::createLinearTransform(0.025);
    temperature->setTransform(xform);
    density->setTransform(xform->copy());
    for (int x = 0; x < 20; ++x)
        for (int y = 0; y < 28; ++y)
            for (int z = 0; z < 20; ++z) {
                const double r2 = ((x - 10) * (x - 10) + (z - 10) * (z - 10)) / 64.0 + (y - 10) * (y - 10) / 196.0;
                if (r2 >= 1.0) continue;
                temperature->tree().setValue(openvdb::Coord(x, y, z), float(900.0 + 1200.0 * (1.0 - r2)));
                density->tree().setValue(openvdb::Coord(x, y, z), float(6.0 * (1.0 - r2)));
            }
    const ColourPipeline pipeline = ColourPipeline::embedded_default();
    BakeSettings bs;
    bs.adaptation.mode = Adaptation::Mode::Blackbody;
    bs.adaptation.temperature_K = 1800.0;
    bs.normalise_temperature_K = 1800.0;  // keep numbers near 1
    const EmissionBaker baker(pipeline, bs, 1800.0);
    const BakedEmission baked = baker.bake(*temperature, density.get(), bs.sigma_a_per_density_per_m);
    openvdb::MetaMap meta;
    baker.annotate(meta);
    const std::string path = (dir / "flame.vdb").string();
    write_vdb_atomic(path, {temperature, density, baked.emission}, meta);

    const GridMedium rgb = GridMedium::load(path, MediumOptions{});
    const Camera cam = default_camera(rgb.bounds(), 40, 48);
    RenderSettings rs;
    rs.march.min_transmittance = 0.0;
    const Image ref = render(rgb, cam, rs);

    // Band discretisation (band integral of the spectrum times the band's mean CMF) is
    // the only difference; it falls as N^-2. Tolerances: the errors measured here
    // (0.186, 0.054, 0.014, 0.00087) with ~30 % headroom.
    const std::vector<std::pair<int, double>> tolerance{{4, 0.25}, {8, 0.07}, {16, 0.02}, {64, 0.0012}};
    double previous = 1e9;
    std::vector<double> errors;
    for (const auto& [bands, tol] : tolerance) {
        MediumOptions mo;
        mo.mode = MediumMode::Spectral;
        mo.bands.count = bands;
        const GridMedium spectral = GridMedium::load(path, mo);
        REQUIRE(spectral.emission_channel_count() == bands);
        RenderSettings ss = rs;
        ss.spectral_to_rgb = spectral_to_rgb_matrix(spectral.bands(), baker.rgb_from_xyz());
        ss.spectral_colour_space = baker.colour_space();
        const Image img = render(spectral, cam, ss);
        const double err = mean_rel(img, ref);
        INFO(bands << " bands: mean relative difference " << err);
        CHECK(err < tol);
        CHECK(err < previous);
        previous = err;
        errors.push_back(err);
    }
    // Second order in the band width: 16 → 64 bands gains at least 8× (16× ideal).
    CHECK(errors[2] / errors[3] > 8.0);
}
