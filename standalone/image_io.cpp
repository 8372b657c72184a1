#include "image_io.hpp"

#include "pyre/error.hpp"
#include "pyre/grid_io.hpp"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

namespace fs = std::filesystem;

namespace pyre {
namespace {

void check_image(const std::string& path, const RGBImage& image) {
    if (image.width <= 0 || image.height <= 0 ||
        image.rgb.size() != static_cast<size_t>(image.width) * static_cast<size_t>(image.height) * 3)
        throw Error(ErrorKind::InvalidArgument,
                    path + ": image buffer does not hold width x height RGB pixels");
}

// Writes through OIIO to a temporary beside `path`, renamed over `path` when complete.
void write_atomic(const std::string& path, const char* format, const OIIO::ImageSpec& spec,
                  OIIO::TypeDesc pixel_type, const void* pixels) {
    require_output_directory(path);
    const std::string tmp = temporary_path_for(path);
    auto out = OIIO::ImageOutput::create(format);
    if (!out) throw Error(ErrorKind::OutputFile, path + ": no " + format + " writer (" + OIIO::geterror() + ")");
    const bool ok = out->open(tmp, spec) && out->write_image(pixel_type, pixels) && out->close();
    if (!ok) {
        const std::string why = out->geterror();
        std::remove(tmp.c_str());
        throw Error(ErrorKind::OutputFile, path + ": write failed (" + why + ")");
    }
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) {
        std::remove(tmp.c_str());
        throw Error(ErrorKind::OutputFile, path + ": rename failed (" + ec.message() + ")");
    }
}

}  // namespace

void write_exr(const std::string& path, const RGBImage& image, const ImageMetadata& metadata) {
    check_image(path, image);
    OIIO::ImageSpec spec(image.width, image.height, 3, OIIO::TypeDesc::FLOAT);
    spec.attribute("compression", "zip");
    spec.attribute("oiio:ColorSpace", image.colour_space);
    spec.attribute("pyre:colour_space", image.colour_space);
    for (const auto& [key, value] : metadata) spec.attribute(key, value);
    write_atomic(path, "openexr", spec, OIIO::TypeDesc::FLOAT, image.rgb.data());
}

void write_display_png(const std::string& path, const RGBImage& image, const ColourPipeline& pipeline,
                       const std::string& display, const std::string& view, double exposure_EV,
                       const ImageMetadata& metadata) {
    check_image(path, image);
    const std::string d = display.empty() ? pipeline.default_display() : display;
    const std::string v = view.empty() ? pipeline.default_view(d) : view;
    const ColourProcessor processor = pipeline.display_processor(image.colour_space, d, v, exposure_EV);
    std::vector<float> shown = image.rgb;
    processor.apply(shown.data(), shown.size() / 3);
    std::vector<unsigned char> bytes(shown.size());
    for (size_t i = 0; i < shown.size(); ++i) {
        const float c = std::isnan(shown[i]) ? 0.0f : std::min(std::max(shown[i], 0.0f), 1.0f);
        bytes[i] = static_cast<unsigned char>(std::lround(c * 255.0f));
    }
    OIIO::ImageSpec spec(image.width, image.height, 3, OIIO::TypeDesc::UINT8);
    spec.attribute("oiio:ColorSpace", d + " / " + v);
    spec.attribute("pyre:display", d);
    spec.attribute("pyre:view", v);
    spec.attribute("pyre:exposure_EV", std::to_string(exposure_EV));
    spec.attribute("pyre:source_colour_space", image.colour_space);
    for (const auto& [key, value] : metadata) spec.attribute(key, value);
    write_atomic(path, "png", spec, OIIO::TypeDesc::UINT8, bytes.data());
}

RGBImage read_rgb_image(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) throw Error(ErrorKind::InputFile, path + ": cannot read image (" + OIIO::geterror() + ")");
    const OIIO::ImageSpec& spec = in->spec();
    // pyre's own attribute first: OIIO rewrites oiio:ColorSpace to its own names.
    std::string space = spec.get_string_attribute("pyre:colour_space");
    if (space.empty()) space = spec.get_string_attribute("oiio:ColorSpace");
    RGBImage image(spec.width, spec.height, space);
    const int channels = std::min(spec.nchannels, 3);
    std::vector<float> all(static_cast<size_t>(spec.width) * static_cast<size_t>(spec.height) *
                           static_cast<size_t>(spec.nchannels));
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, all.data()))
        throw Error(ErrorKind::InputFile, path + ": cannot read pixels (" + in->geterror() + ")");
    for (size_t p = 0; p < static_cast<size_t>(spec.width) * static_cast<size_t>(spec.height); ++p)
        for (int c = 0; c < 3; ++c)
            image.rgb[p * 3 + static_cast<size_t>(c)] =
                all[p * static_cast<size_t>(spec.nchannels) + static_cast<size_t>(std::min(c, channels - 1))];
    return image;
}

}  // namespace pyre
