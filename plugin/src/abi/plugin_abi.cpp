// The C ABI of pyre.h over the C++ core: exceptions stop here and become status codes
// with a thread-local message. Versions 1 and 2 share every function but create, whose
// structs differ; both convert to one set of medium and march settings.
#include "pyre/pyre.h"

#include "pyre/core/error.hpp"
#include "pyre/medium/grid_medium.hpp"
#include "pyre/render/marcher.hpp"
#include "pyre/core/version.hpp"

#include <cmath>
#include <omp.h>
#include <cstddef>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

// The status codes are ErrorKind's values (pyre/error.hpp), cast across the boundary.
static_assert(PYRE_ERROR_INVALID_ARGUMENT == int(pyre::ErrorKind::InvalidArgument));
static_assert(PYRE_ERROR_INPUT_FILE == int(pyre::ErrorKind::InputFile));
static_assert(PYRE_ERROR_OUTPUT_FILE == int(pyre::ErrorKind::OutputFile));
static_assert(PYRE_ERROR_NUMERICAL == int(pyre::ErrorKind::Numerical));
static_assert(PYRE_ERROR_EXTERNAL == int(pyre::ErrorKind::External));
// Version 2's structs: fixed-width fields only, struct_size first.
static_assert(offsetof(pyre_options2, struct_size) == 0 && offsetof(pyre_volume_info2, struct_size) == 0);
static_assert(sizeof(pyre_options2::mode) == 4 && sizeof(pyre_options2::quadrature) == 4);

struct pyre_volume {
    pyre::GridMedium medium;
    std::unique_ptr<pyre::Marcher> marcher;
    std::vector<const char*> channel_name_ptrs;
};

namespace {

thread_local std::string last_error_message;

pyre_status fail(pyre_status status, const std::string& message) {
    last_error_message = message;
    return status;
}

// Runs `body`, turning exceptions into codes.
template <typename F>
pyre_status guarded(F&& body) {
    try {
        last_error_message.clear();
        return body();
    } catch (const pyre::Error& e) {
        return fail(static_cast<pyre_status>(static_cast<int>(e.kind())), e.what());
    } catch (const std::exception& e) {
        return fail(PYRE_ERROR_INTERNAL, std::string("internal error: ") + e.what());
    } catch (...) {
        return fail(PYRE_ERROR_INTERNAL, "internal error: unknown exception");
    }
}

pyre::Vec3 vec(const double v[3]) { return pyre::Vec3(v[0], v[1], v[2]); }

// What both versions' create need, from either version's options.
struct CreateRequest {
    pyre::MediumOptions medium;
    double step_m = 0.0;  // <= 0: the medium's automatic step
    pyre::Quadrature quadrature = pyre::Quadrature::Exact;
    double min_transmittance = 1e-4;
};

// The layout asked for: version 2's options have the field, version 1's do not (auto).
int32_t layout_field(const pyre_options&) { return PYRE_LAYOUT_AUTO; }
int32_t layout_field(const pyre_options2& o) { return o.layout; }

template <typename Options>
pyre_status read_options(const Options* options, const char* struct_name, CreateRequest& request) {
    Options opt{};
    if (options) {
        if (options->struct_size < sizeof(uint32_t) || options->struct_size > sizeof(Options))
            return fail(PYRE_ERROR_VERSION, std::string("create: unknown ") + struct_name + ".struct_size " +
                                                std::to_string(options->struct_size));
        std::memcpy(&opt, options, options->struct_size);
    }
    if (opt.mode != PYRE_MODE_RGB && opt.mode != PYRE_MODE_SPECTRAL)
        return fail(PYRE_ERROR_INVALID_ARGUMENT, std::string("create: ") + struct_name + ".mode " +
                                                     std::to_string(int(opt.mode)) + " is neither RGB (0) nor spectral (1)");
    if (opt.quadrature != PYRE_QUADRATURE_EXACT && opt.quadrature != PYRE_QUADRATURE_EQ5)
        return fail(PYRE_ERROR_INVALID_ARGUMENT, std::string("create: ") + struct_name + ".quadrature " +
                                                     std::to_string(int(opt.quadrature)) +
                                                     " is neither exact (0) nor Eq. 5 (1)");
    const int32_t layout = layout_field(opt);
    if (layout != PYRE_LAYOUT_AUTO && layout != PYRE_LAYOUT_DENSE && layout != PYRE_LAYOUT_SPARSE)
        return fail(PYRE_ERROR_INVALID_ARGUMENT, std::string("create: ") + struct_name + ".layout " +
                                                     std::to_string(int(layout)) +
                                                     " is neither auto (0), dense (1) nor sparse (2)");
    pyre::MediumOptions& mo = request.medium;
    mo.layout = layout == PYRE_LAYOUT_DENSE    ? pyre::MediumLayout::Dense
                : layout == PYRE_LAYOUT_SPARSE ? pyre::MediumLayout::Sparse
                                               : pyre::MediumLayout::Auto;
    mo.mode = opt.mode == PYRE_MODE_SPECTRAL ? pyre::MediumMode::Spectral : pyre::MediumMode::Rgb;
    if (opt.emission_grid) mo.emission_grid = opt.emission_grid;
    if (opt.density_grid) mo.density_grid = opt.density_grid;
    if (opt.temperature_grid) mo.temperature_grid = opt.temperature_grid;
    if (opt.sigma_a_per_density > 0.0) mo.sigma_a_per_density_per_m = opt.sigma_a_per_density;
    if (opt.band_count > 0) mo.bands.count = opt.band_count;
    if (opt.lambda_min_nm > 0.0) mo.bands.lambda_min_nm = opt.lambda_min_nm;
    if (opt.lambda_max_nm > 0.0) mo.bands.lambda_max_nm = opt.lambda_max_nm;
    request.step_m = opt.step_m;
    request.quadrature = opt.quadrature == PYRE_QUADRATURE_EQ5 ? pyre::Quadrature::Eq5 : pyre::Quadrature::Exact;
    request.min_transmittance = opt.min_transmittance < 0.0   ? 0.0
                                : opt.min_transmittance > 0.0 ? opt.min_transmittance
                                                              : 1e-4;
    return PYRE_OK;
}

std::unique_ptr<pyre_volume> open_volume(const char* vdb_path, const CreateRequest& request) {
    auto volume = std::make_unique<pyre_volume>(pyre_volume{pyre::GridMedium::load(vdb_path, request.medium), nullptr, {}});
    pyre::MarchSettings ms;
    ms.step_m = request.step_m > 0.0 ? request.step_m : volume->medium.auto_step_m();
    ms.quadrature = request.quadrature;
    ms.min_transmittance = request.min_transmittance;
    volume->marcher = std::make_unique<pyre::Marcher>(volume->medium, ms);
    for (const auto& name : volume->medium.channel_names()) volume->channel_name_ptrs.push_back(name.c_str());
    return volume;
}

// Version 1's and version 2's info carry the same fields.
template <typename Info>
void describe(const pyre_volume& volume, Info& info) {
    const pyre::Box& b = volume.medium.bounds();
    for (int a = 0; a < 3; ++a) {
        info.bounds_min[a] = b.lo[a];
        info.bounds_max[a] = b.hi[a];
    }
    info.voxel_size_m = volume.medium.voxel_size_m();
    info.auto_step_m = volume.medium.auto_step_m();
    info.step_m = volume.marcher->settings().step_m;
    info.channel_count = volume.medium.channel_count();
    info.channel_names = volume.channel_name_ptrs.data();
    info.colour_space = volume.medium.colour_space().c_str();
}

void copy_error(pyre_status status, char* error, size_t error_size) {
    if (status != PYRE_OK && error && error_size > 0) {
        std::strncpy(error, last_error_message.c_str(), error_size - 1);
        error[error_size - 1] = '\0';
    }
}

pyre_status create_v1(const char* vdb_path, const pyre_options* options, pyre_volume** out, pyre_volume_info* info,
                      char* error, size_t error_size) {
    if (out) *out = nullptr;
    const pyre_status status = guarded([&]() -> pyre_status {
        if (!vdb_path || !out || !info)
            return fail(PYRE_ERROR_INVALID_ARGUMENT, "create: vdb_path, out and info must be non-NULL");
        CreateRequest request;
        if (const pyre_status s = read_options(options, "pyre_options", request); s != PYRE_OK) return s;
        std::unique_ptr<pyre_volume> volume = open_volume(vdb_path, request);
        *info = pyre_volume_info{};
        describe(*volume, *info);
        *out = volume.release();
        return PYRE_OK;
    });
    copy_error(status, error, error_size);
    return status;
}

int32_t create_v2(const char* vdb_path, const pyre_options2* options, pyre_volume** out, pyre_volume_info2* info,
                  char* error, size_t error_size) {
    if (out) *out = nullptr;
    const pyre_status status = guarded([&]() -> pyre_status {
        if (!vdb_path || !out || !info)
            return fail(PYRE_ERROR_INVALID_ARGUMENT, "create: vdb_path, out and info must be non-NULL");
        const uint32_t info_size = info->struct_size;
        if (info_size < sizeof(uint32_t) || info_size > sizeof(pyre_volume_info2))
            return fail(PYRE_ERROR_VERSION, "create: unknown pyre_volume_info2.struct_size " + std::to_string(info_size) +
                                                " (set it to sizeof(pyre_volume_info2))");
        CreateRequest request;
        if (const pyre_status s = read_options(options, "pyre_options2", request); s != PYRE_OK) return s;
        std::unique_ptr<pyre_volume> volume = open_volume(vdb_path, request);
        pyre_volume_info2 full{};
        full.struct_size = info_size;
        describe(*volume, full);
        full.layout = volume->medium.layout() == pyre::MediumLayout::Sparse ? PYRE_LAYOUT_SPARSE : PYRE_LAYOUT_DENSE;
        std::memcpy(info, &full, info_size);  // no field beyond the host's struct
        *out = volume.release();
        return PYRE_OK;
    });
    copy_error(status, error, error_size);
    return status;
}

void destroy(pyre_volume* volume) { delete volume; }

int32_t channel_index(const pyre_volume* volume, const char* name) {
    if (!volume || !name) return -1;
    return volume->medium.channel_index(name);
}

pyre_status ray_extents(const pyre_volume* volume, const double origin[3], const double direction[3],
                        double t_min, double t_max, pyre_interval* out, size_t capacity,
                        size_t* count) {
    return guarded([&]() -> pyre_status {
        if (!volume || !origin || !direction || !count || (capacity > 0 && !out))
            return fail(PYRE_ERROR_INVALID_ARGUMENT, "ray_extents: NULL argument");
        const pyre::Vec3 d = vec(direction);
        const double len = pyre::length(d);
        if (!(len > 0.0) || !std::isfinite(len))
            return fail(PYRE_ERROR_INVALID_ARGUMENT, "ray_extents: direction must be non-zero and finite");
        thread_local std::vector<pyre::RayExtent> extents;
        // March in metres along the unit direction; report in the caller's t.
        volume->medium.ray_extents(pyre::Ray{vec(origin), d / len}, t_min * len, t_max * len, extents);
        *count = extents.size();
        for (size_t k = 0; k < extents.size() && k < capacity; ++k)
            out[k] = pyre_interval{extents[k].t0 / len, extents[k].t1 / len, extents[k].max_sigma_a};
        return PYRE_OK;
    });
}

pyre_status sample(const pyre_volume* volume, const double point[3], float* values) {
    return guarded([&]() -> pyre_status {
        if (!volume || !point || !values) return fail(PYRE_ERROR_INVALID_ARGUMENT, "sample: NULL argument");
        volume->medium.sample(vec(point), values);
        return PYRE_OK;
    });
}

pyre_status sample_batch(const pyre_volume* volume, int32_t channel, size_t n, const double* points,
                         float* values) {
    return guarded([&]() -> pyre_status {
        if (!volume || (n > 0 && (!points || !values)))
            return fail(PYRE_ERROR_INVALID_ARGUMENT, "sample_batch: NULL argument");
        const int nc = volume->medium.channel_count();
        if (channel < 0 || channel >= nc)
            return fail(PYRE_ERROR_INVALID_ARGUMENT,
                        "sample_batch: channel " + std::to_string(channel) + " out of range");
        thread_local std::vector<float> v;
        v.resize(std::size_t(nc));
        for (size_t k = 0; k < n; ++k) {
            volume->medium.sample(vec(points + 3 * k), v.data());
            values[k] = v[std::size_t(channel)];
        }
        return PYRE_OK;
    });
}

pyre_status value_range(const pyre_volume* volume, int32_t channel, const double lo[3],
                        const double hi[3], float* min_value, float* max_value) {
    return guarded([&]() -> pyre_status {
        if (!volume || !lo || !hi || !min_value || !max_value)
            return fail(PYRE_ERROR_INVALID_ARGUMENT, "value_range: NULL argument");
        volume->medium.value_range(channel, vec(lo), vec(hi), min_value, max_value);
        return PYRE_OK;
    });
}

pyre_status integrate(const pyre_volume* volume, const double origin[3], const double direction[3],
                      double t0, double t1, double jitter, float* radiance, float* transmittance) {
    return guarded([&]() -> pyre_status {
        if (!volume || !origin || !direction || !radiance)
            return fail(PYRE_ERROR_INVALID_ARGUMENT, "integrate: NULL argument");
        const pyre::Vec3 d = vec(direction);
        const double len = pyre::length(d);
        if (!(len > 0.0) || !std::isfinite(len))
            return fail(PYRE_ERROR_INVALID_ARGUMENT, "integrate: direction must be non-zero and finite");
        if (!(jitter > 0.0 && jitter <= 1.0))
            return fail(PYRE_ERROR_INVALID_ARGUMENT, "integrate: jitter must lie in (0, 1]");
        const pyre::MarchResult r =
            volume->marcher->integrate(pyre::Ray{vec(origin), d / len}, t0 * len, t1 * len, radiance, jitter);
        if (transmittance) *transmittance = r.transmittance;
        return PYRE_OK;
    });
}

int32_t integrate_batch(const pyre_volume* volume, size_t n, const double* origins, const double* directions,
                        double t0, double t1, const double* jitters, int32_t threads, float* radiance,
                        float* transmittance) {
    return int32_t(guarded([&]() -> pyre_status {
        if (!volume || (n > 0 && (!origins || !directions || !radiance)))
            return fail(PYRE_ERROR_INVALID_ARGUMENT, "integrate_batch: NULL argument");
        if (threads < 0)
            return fail(PYRE_ERROR_INVALID_ARGUMENT,
                        "integrate_batch: threads = " + std::to_string(threads) + ": need >= 0 (0: all cores)");
        // Every ray checked before any is integrated: the call fails whole or not at all.
        for (size_t k = 0; k < n; ++k) {
            const double len = pyre::length(vec(directions + 3 * k));
            if (!(len > 0.0) || !std::isfinite(len))
                return fail(PYRE_ERROR_INVALID_ARGUMENT, "integrate_batch: ray " + std::to_string(k) +
                                                             ": direction must be non-zero and finite");
            if (jitters && !(jitters[k] > 0.0 && jitters[k] <= 1.0))
                return fail(PYRE_ERROR_INVALID_ARGUMENT,
                            "integrate_batch: ray " + std::to_string(k) + ": jitter must lie in (0, 1]");
        }
        const std::size_t ne = std::size_t(volume->medium.channel_count() - 1);
        const long count = long(n);
        const int team = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 64) num_threads(team) if (count > 64)
        for (long k = 0; k < count; ++k) {
            const pyre::Vec3 d = vec(directions + 3 * k);
            const double len = pyre::length(d);
            const pyre::MarchResult r = volume->marcher->integrate(
                pyre::Ray{vec(origins + 3 * k), d / len}, t0 * len, t1 * len, radiance + std::size_t(k) * ne,
                jitters ? jitters[k] : 1.0);
            if (transmittance) transmittance[k] = r.transmittance;
        }
        return PYRE_OK;
    }));
}

const char* last_error() { return last_error_message.c_str(); }

// Version 2's functions but create are version 1's with the status as int32_t.
template <auto F>
struct AsInt32;
template <typename... Args, pyre_status (*F)(Args...)>
struct AsInt32<F> {
    static int32_t call(Args... args) { return int32_t(F(args...)); }
};

}  // namespace

extern "C" PYRE_EXPORT const pyre_api* pyre_plugin_api(uint32_t abi_version) {
    static const pyre_api api_v1 = {
        PYRE_ABI_VERSION_1, sizeof(pyre_api), pyre::version_string(), &create_v1, &destroy, &channel_index,
        &ray_extents, &sample, &sample_batch, &value_range, &integrate, &last_error,
    };
    static const pyre_api2 api_v2 = {
        PYRE_ABI_VERSION_2,
        sizeof(pyre_api2),
        pyre::version_string(),
        &create_v2,
        &destroy,
        &channel_index,
        &AsInt32<&ray_extents>::call,
        &AsInt32<&sample>::call,
        &AsInt32<&sample_batch>::call,
        &AsInt32<&value_range>::call,
        &AsInt32<&integrate>::call,
        &last_error,
        &integrate_batch,
    };
    switch (abi_version) {
    case PYRE_ABI_VERSION_1: return &api_v1;
    case PYRE_ABI_VERSION_2: return reinterpret_cast<const pyre_api*>(&api_v2);
    default: return nullptr;
    }
}
