#include "pyre/colour/colour_pipeline.hpp"

#include "pyre/core/error.hpp"

#include <OpenColorIO/OpenColorIO.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

namespace OCIO = OCIO_NAMESPACE;

namespace pyre {

struct ColourProcessor::Impl {
    OCIO::ConstCPUProcessorRcPtr cpu;
};

struct ColourPipeline::Impl {
    OCIO::ConstConfigRcPtr config;
    std::string description;
    std::string lms_space;       // empty: built-in CAT02
    std::string xyz_space;       // scene-referred XYZ D65 colour space, or empty
    std::string aces_space;      // aces_interchange route when xyz_space is empty
    std::string route;
};

namespace {

constexpr const char* ap0_to_xyz_d65_style = "UTILITY - ACES-AP0_to_CIE-XYZ-D65_BFD";

OCIO::MatrixTransformRcPtr matrix_transform(const Matrix3& m) {
    const double m44[16] = {m.m[0], m.m[1], m.m[2], 0, m.m[3], m.m[4], m.m[5], 0,
                            m.m[6], m.m[7], m.m[8], 0, 0,      0,      0,      1};
    auto t = OCIO::MatrixTransform::Create();
    t->setMatrix(m44);
    return t;
}

OCIO::ColorSpaceTransformRcPtr colour_space_transform(const std::string& src, const std::string& dst) {
    auto t = OCIO::ColorSpaceTransform::Create();
    t->setSrc(src.c_str());
    t->setDst(dst.c_str());
    return t;
}

bool is_scene_referred(const OCIO::ConstConfigRcPtr& config, const char* name) {
    auto cs = config->getColorSpace(name);
    return cs && cs->getReferenceSpaceType() == OCIO::REFERENCE_SPACE_SCENE;
}

std::string role_space(const OCIO::ConstConfigRcPtr& config, const char* role) {
    if (!config->hasRole(role)) return {};
    auto cs = config->getColorSpace(role);
    return cs ? cs->getName() : std::string();
}

// The matrix of a processor made only of matrix ops (offset zero); nullopt otherwise.
std::optional<Matrix3> linear_matrix(const OCIO::ConstProcessorRcPtr& processor) {
    auto optimized = processor->getOptimizedProcessor(OCIO::BIT_DEPTH_F32, OCIO::BIT_DEPTH_F32,
                                                      OCIO::OPTIMIZATION_DEFAULT);
    auto group = optimized->createGroupTransform();
    Matrix3 total = Matrix3::identity();
    for (int i = 0; i < group->getNumTransforms(); ++i) {
        auto t = group->getTransform(i);
        auto mt = OCIO::DynamicPtrCast<const OCIO::MatrixTransform>(t);
        if (!mt) return std::nullopt;
        double m44[16], offset[4];
        mt->getMatrix(m44);
        mt->getOffset(offset);
        for (int k = 0; k < 3; ++k)
            if (std::abs(offset[k]) > 1e-12 || std::abs(m44[4 * k + 3]) > 1e-12 ||
                std::abs(m44[12 + k]) > 1e-12)
                return std::nullopt;
        Matrix3 m{{m44[0], m44[1], m44[2], m44[4], m44[5], m44[6], m44[8], m44[9], m44[10]}};
        if (mt->getDirection() == OCIO::TRANSFORM_DIR_INVERSE) m = m.inverse();
        total = m * total;
    }
    return total;
}

std::string join(const std::vector<std::string>& names) {
    std::string out;
    for (const auto& n : names) out += (out.empty() ? "" : ", ") + ("'" + n + "'");
    return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// ColourProcessor

void ColourProcessor::apply(float* rgb, std::size_t pixel_count) const {
    if (pixel_count == 0) return;
    // OCIO image descriptions take long dimensions: process in rows of at most 2^20 pixels.
    const std::size_t row = std::size_t(1) << 20;
    for (std::size_t start = 0; start < pixel_count; start += row) {
        const long n = static_cast<long>(std::min(row, pixel_count - start));
        OCIO::PackedImageDesc desc(rgb + 3 * start, n, 1, 3);
        impl_->cpu->apply(desc);
    }
}

RGB ColourProcessor::apply(const RGB& in, const std::string& out_space) const {
    float p[3] = {static_cast<float>(in.r), static_cast<float>(in.g), static_cast<float>(in.b)};
    impl_->cpu->applyRGB(p);
    return {p[0], p[1], p[2], out_space};
}

// ---------------------------------------------------------------------------------------
// ColourPipeline: loading

namespace {
std::shared_ptr<const ColourPipeline::Impl> make_impl(OCIO::ConstConfigRcPtr config,
                                                     const std::string& description);

// The LUT files of `t` (and of the transforms it groups) that exist but are not regular
// files: OCIO would block reading a FIFO or never finish a device. Missing files are
// left to OCIO's own error, when the transform is used.
void require_regular_luts(const OCIO::ConstConfigRcPtr& config, const OCIO::ConstTransformRcPtr& t,
                          const std::string& config_name, const std::string& owner) {
    if (!t) return;
    if (const auto group = OCIO::DynamicPtrCast<const OCIO::GroupTransform>(t)) {
        for (int i = 0; i < group->getNumTransforms(); ++i)
            require_regular_luts(config, group->getTransform(i), config_name, owner);
        return;
    }
    const auto file = OCIO::DynamicPtrCast<const OCIO::FileTransform>(t);
    if (!file || !file->getSrc()) return;
    std::string resolved;
    try {
        resolved = config->getCurrentContext()->resolveFileLocation(file->getSrc());
    } catch (const std::exception&) {
        return;
    }
    std::error_code ec;
    if (std::filesystem::exists(resolved, ec) && !std::filesystem::is_regular_file(resolved, ec))
        throw Error(ErrorKind::External, "OCIO config '" + config_name + "' cannot be used: the file '" +
                                             file->getSrc() + "' of " + owner + " (" + resolved +
                                             ") is not a regular file (a directory, FIFO or device)");
}

// Every colour space's, look's, view transform's and named transform's LUT files.
void require_regular_luts(const OCIO::ConstConfigRcPtr& config, const std::string& config_name) {
    const int spaces = config->getNumColorSpaces(OCIO::SEARCH_REFERENCE_SPACE_ALL, OCIO::COLORSPACE_ALL);
    for (int i = 0; i < spaces; ++i) {
        const char* name = config->getColorSpaceNameByIndex(OCIO::SEARCH_REFERENCE_SPACE_ALL, OCIO::COLORSPACE_ALL, i);
        const OCIO::ConstColorSpaceRcPtr cs = config->getColorSpace(name);
        if (!cs) continue;
        const std::string owner = std::string("colour space '") + name + "'";
        require_regular_luts(config, cs->getTransform(OCIO::COLORSPACE_DIR_TO_REFERENCE), config_name, owner);
        require_regular_luts(config, cs->getTransform(OCIO::COLORSPACE_DIR_FROM_REFERENCE), config_name, owner);
    }
    for (int i = 0; i < config->getNumLooks(); ++i) {
        const char* name = config->getLookNameByIndex(i);
        const OCIO::ConstLookRcPtr look = config->getLook(name);
        if (!look) continue;
        const std::string owner = std::string("look '") + name + "'";
        require_regular_luts(config, look->getTransform(), config_name, owner);
        require_regular_luts(config, look->getInverseTransform(), config_name, owner);
    }
    for (int i = 0; i < config->getNumViewTransforms(); ++i) {
        const char* name = config->getViewTransformNameByIndex(i);
        const OCIO::ConstViewTransformRcPtr vt = config->getViewTransform(name);
        if (!vt) continue;
        const std::string owner = std::string("view transform '") + name + "'";
        require_regular_luts(config, vt->getTransform(OCIO::VIEWTRANSFORM_DIR_TO_REFERENCE), config_name, owner);
        require_regular_luts(config, vt->getTransform(OCIO::VIEWTRANSFORM_DIR_FROM_REFERENCE), config_name, owner);
    }
    for (int i = 0; i < config->getNumNamedTransforms(OCIO::NAMEDTRANSFORM_ALL); ++i) {
        const char* name = config->getNamedTransformNameByIndex(OCIO::NAMEDTRANSFORM_ALL, i);
        const OCIO::ConstNamedTransformRcPtr nt = config->getNamedTransform(name);
        if (!nt) continue;
        const std::string owner = std::string("named transform '") + name + "'";
        require_regular_luts(config, nt->getTransform(OCIO::TRANSFORM_DIR_FORWARD), config_name, owner);
        require_regular_luts(config, nt->getTransform(OCIO::TRANSFORM_DIR_INVERSE), config_name, owner);
    }
}
}  // namespace

ColourPipeline ColourPipeline::from_file(const std::string& path) {
    // A FIFO or device would block OCIO's reader or never end: only regular files.
    std::error_code ec;
    if (!std::filesystem::exists(path, ec))
        throw Error(ErrorKind::External, "OCIO config '" + path + "' cannot be used: no such file");
    if (!std::filesystem::is_regular_file(path, ec))
        throw Error(ErrorKind::External, "OCIO config '" + path +
                                             "' cannot be used: not a regular file (a directory, FIFO or device)");
    OCIO::ConstConfigRcPtr config;
    try {
        config = OCIO::Config::CreateFromFile(path.c_str());
        config->validate();
    } catch (const std::exception& e) {
        throw Error(ErrorKind::External,
                    "OCIO config '" + path + "' cannot be used: " + std::string(e.what()));
    }
    require_regular_luts(config, path);
    ColourPipeline p;
    // The absolute path: outputs record it (pyre:ocio_config), and a reader elsewhere,
    // another working directory or a farm node, must find the same file.
    const std::filesystem::path absolute = std::filesystem::absolute(path, ec);
    p.impl_ = make_impl(config, ec ? path : absolute.lexically_normal().string());
    return p;
}

ColourPipeline ColourPipeline::from_text(const std::string& yaml, const std::string& description) {
    OCIO::ConstConfigRcPtr config;
    try {
        std::istringstream in(yaml);
        config = OCIO::Config::CreateFromStream(in);
        config->validate();
    } catch (const std::exception& e) {
        throw Error(ErrorKind::External,
                    "OCIO config '" + description + "' cannot be used: " + std::string(e.what()));
    }
    ColourPipeline p;
    p.impl_ = make_impl(config, description);
    return p;
}

ColourPipeline ColourPipeline::embedded_default() {
    static const ColourPipeline pipeline =
        from_text(embedded::default_ocio_config, "pyre built-in config");
    return pipeline;
}

ColourPipeline ColourPipeline::load(const std::string& ocio_path) {
    if (!ocio_path.empty()) return from_file(ocio_path);
    const char* env = std::getenv("OCIO");
    if (env && *env) return from_file(env);
    return embedded_default();
}

namespace {
std::shared_ptr<const ColourPipeline::Impl> make_impl(OCIO::ConstConfigRcPtr config,
                                                     const std::string& description) {
    auto impl = std::make_shared<ColourPipeline::Impl>();
    impl->config = config;
    impl->description = description;

    // The CAT02 LMS space: by name or alias (getColorSpace resolves both), scene-referred.
    for (const char* name : {"CAT02-LMS", "cat02_lms"})
        if (is_scene_referred(config, name)) {
            impl->lms_space = config->getColorSpace(name)->getName();
            break;
        }
    // The XYZ D65 interchange: the role when it is scene-referred (in the ACES studio
    // configs it is display-referred, where a transform to scene spaces would pass a
    // view transform), else aces_interchange with the AP0 → XYZ D65 matrix.
    const std::string xyz_role = role_space(config, OCIO::ROLE_INTERCHANGE_DISPLAY);
    const std::string aces_role = role_space(config, OCIO::ROLE_INTERCHANGE_SCENE);
    if (!xyz_role.empty() && is_scene_referred(config, xyz_role.c_str())) {
        impl->xyz_space = xyz_role;
        impl->route = "cie_xyz_d65_interchange '" + xyz_role + "'";
    } else if (!aces_role.empty() && is_scene_referred(config, aces_role.c_str())) {
        impl->aces_space = aces_role;
        impl->route = "aces_interchange '" + aces_role + "' + AP0 to XYZ D65 (Bradford, OCIO built-in)";
    } else if (is_scene_referred(config, "CIE-XYZ-D65")) {
        impl->xyz_space = config->getColorSpace("CIE-XYZ-D65")->getName();
        impl->route = "colour space '" + impl->xyz_space + "'";
    } else {
        throw Error(ErrorKind::External,
                    "OCIO config '" + description +
                        "' has no scene-referred CIE XYZ D65 space: pyre needs the role "
                        "cie_xyz_d65_interchange (scene-referred) or aces_interchange");
    }
    return impl;
}
}  // namespace

// ---------------------------------------------------------------------------------------
// ColourPipeline: queries

const std::string& ColourPipeline::description() const { return impl_->description; }

std::string ColourPipeline::config_name() const {
    const char* n = impl_->config->getName();
    return n ? n : "";
}

std::vector<std::string> ColourPipeline::colour_space_names() const {
    std::vector<std::string> names;
    const auto& c = impl_->config;
    const int n = c->getNumColorSpaces(OCIO::SEARCH_REFERENCE_SPACE_ALL, OCIO::COLORSPACE_ALL);
    for (int i = 0; i < n; ++i)
        names.emplace_back(
            c->getColorSpaceNameByIndex(OCIO::SEARCH_REFERENCE_SPACE_ALL, OCIO::COLORSPACE_ALL, i));
    return names;
}

std::string ColourPipeline::scene_linear_space() const {
    const std::string s = role_space(impl_->config, OCIO::ROLE_SCENE_LINEAR);
    if (s.empty())
        throw Error(ErrorKind::External,
                    "OCIO config '" + impl_->description + "' has no scene_linear role");
    return s;
}

std::string ColourPipeline::require_colour_space(const std::string& name,
                                                 const std::string& option) const {
    auto cs = impl_->config->getColorSpace(name.c_str());
    if (!cs)
        throw Error(ErrorKind::InvalidArgument,
                    option + ": unknown colour space '" + name + "' in OCIO config '" +
                        impl_->description + "'; valid colour spaces: " +
                        join(colour_space_names()));
    return cs->getName();
}

namespace {
// Why `name` cannot hold emission (empty when it can).
std::string not_emission_space(const ColourPipeline& pipeline, const OCIO::ConstConfigRcPtr& config,
                               const std::string& name) {
    const auto cs = config->getColorSpace(name.c_str());
    if (cs && cs->isData())
        return "is a data space (isdata: true): OCIO passes its values through unconverted, so emission would "
               "be written unconverted and labelled as data";
    try {
        (void)pipeline.rgb_from_xyz(name, std::nullopt);
    } catch (const Error&) {
        return "is not a linear map of CIE XYZ (an encoded or display space)";
    }
    return {};
}
}  // namespace

std::vector<std::string> ColourPipeline::emission_space_names() const {
    std::vector<std::string> out;
    for (const auto& name : colour_space_names())
        if (not_emission_space(*this, impl_->config, name).empty()) out.push_back(name);
    return out;
}

std::string ColourPipeline::require_emission_space(const std::string& name, const std::string& option) const {
    const auto cs = impl_->config->getColorSpace(name.c_str());
    if (!cs)
        throw Error(ErrorKind::InvalidArgument, option + ": unknown colour space '" + name + "' in OCIO config '" +
                                                    impl_->description +
                                                    "'; emission can be in: " + join(emission_space_names()));
    const std::string canonical = cs->getName();
    const std::string why = not_emission_space(*this, impl_->config, canonical);
    if (!why.empty())
        throw Error(ErrorKind::InvalidArgument, option + ": colour space '" + canonical + "' " + why +
                                                    "; emission can be in: " + join(emission_space_names()));
    return canonical;
}

bool ColourPipeline::has_cat02_lms_space() const { return !impl_->lms_space.empty(); }

std::string ColourPipeline::xyz_route() const { return impl_->route; }

std::string ColourPipeline::fallback_notice() const {
    if (has_cat02_lms_space()) return {};
    return "OCIO config '" + impl_->description +
           "' has no CAT02 LMS colour space (CAT02-LMS): using pyre's built-in CAT02 matrices "
           "around " + impl_->route;
}

// ---------------------------------------------------------------------------------------
// ColourPipeline: transforms

namespace {

// Transform from pyre's XYZ D65 to colour space `space` of the config.
OCIO::TransformRcPtr xyz_to_space(const ColourPipeline::Impl& impl, const std::string& space) {
    if (!impl.xyz_space.empty()) return colour_space_transform(impl.xyz_space, space);
    auto group = OCIO::GroupTransform::Create();
    auto ap0 = OCIO::BuiltinTransform::Create();
    ap0->setStyle(ap0_to_xyz_d65_style);
    ap0->setDirection(OCIO::TRANSFORM_DIR_INVERSE);
    group->appendTransform(ap0);
    group->appendTransform(colour_space_transform(impl.aces_space, space));
    return group;
}

OCIO::TransformRcPtr space_to_xyz(const ColourPipeline::Impl& impl, const std::string& space) {
    auto t = xyz_to_space(impl, space);
    t->setDirection(OCIO::TRANSFORM_DIR_INVERSE);
    return t;
}

Matrix3 processor_matrix(const ColourPipeline::Impl& impl, const OCIO::ConstTransformRcPtr& t,
                         const std::string& what) {
    auto m = linear_matrix(impl.config->getProcessor(t));
    if (!m)
        throw Error(ErrorKind::External, "OCIO config '" + impl.description + "': " + what +
                                             " is not a linear (matrix) transform");
    return *m;
}

// LMS from XYZ as the config (or the built-in fallback) defines it.
Matrix3 lms_from_xyz(const ColourPipeline::Impl& impl) {
    if (impl.lms_space.empty()) return colour_facts::cat02_lms_from_xyz;
    return processor_matrix(impl, xyz_to_space(impl, impl.lms_space), "XYZ to " + impl.lms_space);
}

OCIO::GroupTransformRcPtr adaptation_group(const ColourPipeline& pipeline,
                                           const ColourPipeline::Impl& impl,
                                           const std::string& space,
                                           const std::optional<XYZ>& adapting_white) {
    auto group = OCIO::GroupTransform::Create();
    if (adapting_white) {
        const auto g = pipeline.von_kries_gains(*adapting_white);
        // Seed §3 / Nguyen02: von Kries in CAT02 LMS, XYZ → LMS → diag → LMS → XYZ.
        if (impl.lms_space.empty()) {
            group->appendTransform(matrix_transform(colour_facts::cat02_lms_from_xyz));
            group->appendTransform(matrix_transform(Matrix3::diagonal(g[0], g[1], g[2])));
            group->appendTransform(matrix_transform(colour_facts::cat02_lms_from_xyz.inverse()));
        } else {
            group->appendTransform(xyz_to_space(impl, impl.lms_space));
            group->appendTransform(matrix_transform(Matrix3::diagonal(g[0], g[1], g[2])));
            group->appendTransform(space_to_xyz(impl, impl.lms_space));
        }
    }
    group->appendTransform(xyz_to_space(impl, space));
    return group;
}

ColourProcessor make_processor(const OCIO::ConstConfigRcPtr& config,
                               const OCIO::ConstTransformRcPtr& t, const std::string& what,
                               const std::string& description) {
    auto impl = std::make_shared<ColourProcessor::Impl>();
    try {
        impl->cpu = config->getProcessor(t)->getOptimizedCPUProcessor(
            OCIO::BIT_DEPTH_F32, OCIO::BIT_DEPTH_F32, OCIO::OPTIMIZATION_DEFAULT);
    } catch (const std::exception& e) {
        throw Error(ErrorKind::External, "OCIO config '" + description + "': cannot build " +
                                             what + ": " + e.what());
    }
    return ColourProcessor(impl);
}

}  // namespace

std::array<double, 3> ColourPipeline::von_kries_gains(const XYZ& adapting_white) const {
    if (!(adapting_white.Y > 0.0))
        throw Error(ErrorKind::InvalidArgument, "adapting white must have Y > 0");
    // Whites at equal luminance: adaptation changes colour, not brightness.
    const XYZ w = normalised_to_unit_Y(adapting_white);
    const XYZ d65 = xyz_from_chromaticity(colour_facts::D65_xy, 1.0);
    const Matrix3 M = lms_from_xyz(*impl_);
    const auto lms_w = M.apply({w.X, w.Y, w.Z});
    const auto lms_d65 = M.apply({d65.X, d65.Y, d65.Z});
    std::array<double, 3> g{};
    for (size_t i = 0; i < 3; ++i) {
        if (!(std::abs(lms_w[i]) > 0.0))
            throw Error(ErrorKind::Numerical, "adapting white has a zero CAT02 cone response");
        g[i] = lms_d65[i] / lms_w[i];
    }
    return g;
}

RGBFromXYZ ColourPipeline::rgb_from_xyz(const std::string& space,
                                        const std::optional<XYZ>& adapting_white) const {
    const std::string name = require_colour_space(space, "colour space");
    OCIO::ConstProcessorRcPtr processor;
    try {
        processor = impl_->config->getProcessor(adaptation_group(*this, *impl_, name, adapting_white));
    } catch (const std::exception& e) {
        throw Error(ErrorKind::External, "OCIO config '" + impl_->description +
                                             "': cannot build XYZ to '" + name + "': " + e.what());
    }
    auto m = linear_matrix(processor);
    if (!m)
        throw Error(ErrorKind::InvalidArgument,
                    "colour space '" + name +
                        "' is not linear in XYZ (an encoded or display space): emission is "
                        "baked scene-linear; choose a linear space such as '" +
                        scene_linear_space() + "'");
    return {*m, name};
}

std::array<double, 3> ColourPipeline::luminance_weights(const std::string& space) const {
    const Matrix3 xyz_from_rgb = rgb_from_xyz(space, std::nullopt).matrix.inverse();
    return {xyz_from_rgb(1, 0), xyz_from_rgb(1, 1), xyz_from_rgb(1, 2)};
}

ColourProcessor ColourPipeline::processor_from_xyz(const std::string& space,
                                                   const std::optional<XYZ>& adapting_white) const {
    const std::string name = require_colour_space(space, "colour space");
    return make_processor(impl_->config, adaptation_group(*this, *impl_, name, adapting_white),
                          "XYZ to '" + name + "'", impl_->description);
}

ColourProcessor ColourPipeline::processor(const std::string& src_space, const std::string& space) const {
    const std::string src = require_colour_space(src_space, "source colour space");
    const std::string dst = require_colour_space(space, "colour space");
    return make_processor(impl_->config, colour_space_transform(src, dst),
                          "'" + src + "' to '" + dst + "'", impl_->description);
}

bool ColourPipeline::has_colour_space(const std::string& name) const {
    return impl_->config->getColorSpace(name.c_str()) != nullptr;
}

std::optional<ColourPipeline> ColourPipeline::recorded(const std::string& description) {
    if (description.empty()) return std::nullopt;
    if (description == embedded_default().description()) return embedded_default();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(description, ec)) return std::nullopt;
    try {
        return from_file(description);
    } catch (const Error&) {
        return std::nullopt;
    }
}

Matrix3 ColourPipeline::matrix_from_config(const ColourPipeline& source, const std::string& src_space,
                                           const std::string& space) const {
    const std::string src = source.require_colour_space(src_space, "source colour space");
    const std::string dst = require_colour_space(space, "colour space");
    const std::string what = "'" + src + "' of OCIO config '" + source.description() + "' to '" + dst +
                             "' of OCIO config '" + impl_->description + "'";
    OCIO::ConstProcessorRcPtr processor;
    try {
        processor = OCIO::Config::GetProcessorFromConfigs(source.impl_->config, src.c_str(), impl_->config,
                                                          dst.c_str());
    } catch (const std::exception& e) {
        throw Error(ErrorKind::InvalidArgument,
                    "no route from " + what + " (both configs need the interchange role aces_interchange): " +
                        e.what());
    }
    const std::optional<Matrix3> m = linear_matrix(processor);
    if (!m) throw Error(ErrorKind::InvalidArgument, "the route from " + what + " is not a linear map");
    return *m;
}

std::string ColourPipeline::role_colour_space(const std::string& role) const {
    return role_space(impl_->config, role.c_str());
}

std::string ColourPipeline::interchange_roles_of(const std::string& space) const {
    auto cs = impl_->config->getColorSpace(space.c_str());
    if (!cs) return {};
    std::string roles;
    for (const char* role : {"aces_interchange", "cie_xyz_d65_interchange"})
        if (role_space(impl_->config, role) == cs->getName()) roles += (roles.empty() ? "" : ",") + std::string(role);
    return roles;
}

std::string ColourPipeline::default_display() const {
    const char* d = impl_->config->getDefaultDisplay();
    return d ? d : "";
}

std::string ColourPipeline::default_view(const std::string& display) const {
    const char* v = impl_->config->getDefaultView(display.c_str());
    return v ? v : "";
}

std::vector<std::string> ColourPipeline::displays() const {
    std::vector<std::string> out;
    for (int i = 0; i < impl_->config->getNumDisplays(); ++i)
        out.emplace_back(impl_->config->getDisplay(i));
    return out;
}

std::vector<std::string> ColourPipeline::views(const std::string& display) const {
    std::vector<std::string> out;
    for (int i = 0; i < impl_->config->getNumViews(display.c_str()); ++i)
        out.emplace_back(impl_->config->getView(display.c_str(), i));
    return out;
}

ColourProcessor ColourPipeline::display_processor(const std::string& src_space,
                                                  const std::string& display_name,
                                                  const std::string& view_name,
                                                  double exposure_EV) const {
    const std::string src = require_colour_space(src_space, "source colour space");
    const std::string display = display_name.empty() ? default_display() : display_name;
    const auto all_displays = displays();
    if (std::find(all_displays.begin(), all_displays.end(), display) == all_displays.end())
        throw Error(ErrorKind::InvalidArgument, "unknown display '" + display +
                                                    "' in OCIO config '" + impl_->description +
                                                    "'; displays: " + join(all_displays));
    const std::string view = view_name.empty() ? default_view(display) : view_name;
    const auto all_views = views(display);
    if (std::find(all_views.begin(), all_views.end(), view) == all_views.end())
        throw Error(ErrorKind::InvalidArgument, "unknown view '" + view + "' of display '" +
                                                    display + "'; views: " + join(all_views));
    auto group = OCIO::GroupTransform::Create();
    const double gain = std::exp2(exposure_EV);
    group->appendTransform(matrix_transform(Matrix3::diagonal(gain, gain, gain)));
    auto dv = OCIO::DisplayViewTransform::Create();
    dv->setSrc(src.c_str());
    dv->setDisplay(display.c_str());
    dv->setView(view.c_str());
    group->appendTransform(dv);
    return make_processor(impl_->config, group,
                          "display '" + display + "' view '" + view + "' from '" + src + "'",
                          impl_->description);
}

}  // namespace pyre
