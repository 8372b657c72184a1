#include "medium/medium_source.hpp"

#include <cmath>
#include <cstdio>

#include <cstdlib>

namespace pyre::detail {

std::string describe_grid_list(const std::vector<std::pair<std::string, std::string>>& grids) {
    std::string out;
    for (const auto& [name, type] : grids) out += (out.empty() ? "" : ", ") + name + " (" + type + ")";
    return out.empty() ? "no grids" : out;
}

std::optional<double> numeric_value(const VdbMetaValue& value) {
    if (const auto* f = std::get_if<float>(&value)) return *f;
    if (const auto* d = std::get_if<double>(&value)) return *d;
    if (const auto* i = std::get_if<std::int32_t>(&value)) return *i;
    if (const auto* l = std::get_if<std::int64_t>(&value)) return static_cast<double>(*l);
    if (const auto* s = std::get_if<std::string>(&value)) {
        char* end = nullptr;
        const double v = std::strtod(s->c_str(), &end);
        if (end != s->c_str()) return v;
    }
    return std::nullopt;
}

std::string string_value(const VdbMetaValue& value) {
    if (const auto* s = std::get_if<std::string>(&value)) return *s;
    return {};
}

std::optional<Vec3> vec3_value(const VdbMetaValue& value) {
    if (const auto* v = std::get_if<std::array<double, 3>>(&value)) return Vec3((*v)[0], (*v)[1], (*v)[2]);
    return std::nullopt;
}

Error not_axis_aligned(const std::string& path, const std::string& grid) {
    return Error(ErrorKind::InputFile,
                 path + ": grid '" + grid +
                     "' has a rotated, non-uniform or non-linear transform; the marcher needs "
                     "axis-aligned cubic voxels");
}

void require_voxel_size(const std::string& path, const std::string& grid, const double (&size_m)[3]) {
    for (const double h : size_m)
        if (!(std::isfinite(h) && h >= kMinVoxelSize_m && h <= kMaxVoxelSize_m)) {
            char text[160];
            std::snprintf(text, sizeof text, "%.6g x %.6g x %.6g m", size_m[0], size_m[1], size_m[2]);
            throw Error(ErrorKind::InputFile, path + ": grid '" + grid + "' has voxels of " + text +
                                                  ": a voxel must be a finite length between 1 nm and 1000 km "
                                                  "(a corrupt transform, or a file in other units)");
        }
}

}  // namespace pyre::detail
