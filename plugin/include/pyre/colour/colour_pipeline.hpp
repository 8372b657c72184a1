#pragma once
// The OCIO side of pyre: which config, which colour spaces, and the chromatic
// adaptation chain built at run time as one OCIO GroupTransform:
//   config XYZ → CAT02 LMS (config) → von Kries diagonal (computed) → XYZ (config) → space.
// OCIO folds the group into one 3x3 matrix, which pyre then applies per voxel.
// OCIO types stay out of this header.
#include "pyre/colour/colour.hpp"

#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace pyre {

namespace embedded {
extern const char default_ocio_config[];  // ocio/config.ocio, compiled in
}

// Applies an OCIO CPU processor (float32 in and out) to packed RGB pixels in place.
// Immutable and safe to share between threads.
class ColourProcessor {
public:
    struct Impl;  // OCIO's CPU processor, opaque here
    ColourProcessor() = default;
    explicit ColourProcessor(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}

    void apply(float* rgb, std::size_t pixel_count) const;
    RGB apply(const RGB& in, const std::string& out_space) const;

private:
    std::shared_ptr<const Impl> impl_;
};

class ColourPipeline {
public:
    // The config chosen like every pyre command does: `ocio_path` when non-empty, else
    // the file named by $OCIO when set and non-empty, else pyre's embedded config.
    // Throws pyre::Error(External) naming the config and OCIO's reason when it cannot
    // be read or is invalid.
    static ColourPipeline load(const std::string& ocio_path = "");
    static ColourPipeline from_file(const std::string& path);
    static ColourPipeline from_text(const std::string& yaml, const std::string& description);
    static ColourPipeline embedded_default();

    // "pyre built-in config" or the config's path: written into metadata.
    const std::string& description() const;
    // The config's `name` field (may be empty).
    std::string config_name() const;

    std::vector<std::string> colour_space_names() const;
    // The colour space the role scene_linear names.
    std::string scene_linear_space() const;
    // Throws pyre::Error(InvalidArgument) naming `option`, `name`, and the valid spaces
    // when `name` is not a colour space (or role/alias) of the config. Returns the
    // space's canonical name.
    std::string require_colour_space(const std::string& name, const std::string& option) const;
    // The spaces emission can be baked into or read from: scene-linear, a linear map of
    // CIE XYZ, and not data (OCIO's `isdata: true` spaces, such as Raw or Blender's
    // Non-Color, pass values through untouched, so XYZ or ACES values would be labelled
    // as data).
    std::vector<std::string> emission_space_names() const;
    // require_colour_space, and throws pyre::Error(InvalidArgument) naming `option`, the
    // space, why, and emission_space_names() when it is not one of them.
    std::string require_emission_space(const std::string& name, const std::string& option) const;

    // True when the config has a CAT02 LMS colour space (named `CAT02-LMS`, or with that
    // alias); otherwise pyre's built-in CAT02 matrices are used around the config's XYZ.
    bool has_cat02_lms_space() const;
    // How the config's CIE XYZ D65 is reached, e.g. "colour space CIE-XYZ-D65" or
    // "aces_interchange ACES2065-1 + AP0→XYZ D65 (Bradford)".
    std::string xyz_route() const;
    // A one-line notice when the built-in CAT02 fallback is in use, else empty.
    std::string fallback_notice() const;

    // von Kries gains in CAT02 LMS adapting `adapting_white` to D65, both whites
    // normalised to Y = 1 (adaptation changes colour, not brightness).
    std::array<double, 3> von_kries_gains(const XYZ& adapting_white) const;

    // XYZ (D65-referred) → [adaptation from adapting_white to D65] → `space`, built as
    // one GroupTransform and read back as a matrix. Throws pyre::Error(InvalidArgument)
    // when the chain is not linear (an encoded space such as a display's): emission
    // is baked scene-linear.
    RGBFromXYZ rgb_from_xyz(const std::string& space,
                            const std::optional<XYZ>& adapting_white) const;
    // CIE Y of linear RGB in `space` as weights, Y = w·RGB: the Y row of the inverse
    // of rgb_from_xyz(space, no adaptation) (for linear Rec.709: 0.2126, 0.7152,
    // 0.0722). Throws like rgb_from_xyz for a space that is not linear in XYZ.
    std::array<double, 3> luminance_weights(const std::string& space) const;
    // The same chain as an OCIO processor (any space, linear or not).
    ColourProcessor processor_from_xyz(const std::string& space,
                                       const std::optional<XYZ>& adapting_white) const;
    // Colour space `src_space` → `space` (plain ColorSpaceTransform).
    ColourProcessor processor(const std::string& src_space, const std::string& space) const;

    // True when `name` is a colour space (or role/alias) of the config.
    bool has_colour_space(const std::string& name) const;
    // The config an output records in `pyre:ocio_config` (description()): pyre's embedded
    // config for "pyre built-in config", the file when that path can be read; none
    // otherwise (a config of another machine, say).
    static std::optional<ColourPipeline> recorded(const std::string& description);
    // Linear RGB in `src_space` of `source`'s config → `space` of this config, through
    // the interchange role both configs define (OCIO 2.1's processor between configs:
    // aces_interchange for scene-referred spaces), as a matrix. Throws pyre::Error
    // (InvalidArgument) naming both configs when there is no such route or either space
    // is not linear.
    Matrix3 matrix_from_config(const ColourPipeline& source, const std::string& src_space,
                               const std::string& space) const;
    // The interchange roles (aces_interchange, cie_xyz_d65_interchange) that name
    // `space` in this config, comma-separated ("" when none): a colour every config
    // defining the role means alike.
    std::string interchange_roles_of(const std::string& space) const;
    // The space a role names here ("" when the config lacks the role).
    std::string role_colour_space(const std::string& role) const;

    // Display output: `exposure_EV` (a scene-linear gain 2^EV) then the display/view
    // of the config. Empty `display`/`view` mean the config's defaults.
    ColourProcessor display_processor(const std::string& src_space, const std::string& display,
                                      const std::string& view, double exposure_EV) const;
    std::string default_display() const;
    std::string default_view(const std::string& display) const;
    std::vector<std::string> displays() const;
    std::vector<std::string> views(const std::string& display) const;

    struct Impl;

private:
    std::shared_ptr<const Impl> impl_;
};

}  // namespace pyre
