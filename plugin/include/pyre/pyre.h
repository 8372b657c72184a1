/* pyre's render-stage plugin: a versioned C ABI over the emission–absorption medium
 * and the ray marcher of Nilsson & Kinner 2013 (docs/render.md).
 *
 * One exported symbol, pyre_plugin_api(), returns a table of functions. The shape is
 * the one production renderers use for volume plugins (Arnold's volume API,
 * RenderMan's ImplicitField): create a volume from a VDB file, ask for its bounds,
 * channels and ray intervals with majorants, sample it, or let the plugin integrate
 * a ray. No C++ types, STL containers or exceptions cross this boundary; errors come
 * back as status codes with a message. Every function except create and destroy is
 * safe to call from many threads at once on the same volume.
 *
 * Units: world space in metres (the VDB's), σa in 1/m, emission in the file's units
 * (radiance per metre of path), wavelengths in nm.
 */
#ifndef PYRE_PYRE_H
#define PYRE_PYRE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define PYRE_ABI_VERSION 1u

#if defined(_WIN32)
#define PYRE_EXPORT __declspec(dllexport)
#else
#define PYRE_EXPORT __attribute__((visibility("default")))
#endif

typedef enum pyre_status {
    PYRE_OK = 0,
    PYRE_ERROR_INTERNAL = 1,
    PYRE_ERROR_INVALID_ARGUMENT = 2,
    PYRE_ERROR_INPUT_FILE = 3,
    PYRE_ERROR_OUTPUT_FILE = 4,
    PYRE_ERROR_NUMERICAL = 5,
    PYRE_ERROR_EXTERNAL = 6,
    PYRE_ERROR_VERSION = 10 /* the requested ABI version is not provided */
} pyre_status;

typedef enum pyre_mode { PYRE_MODE_RGB = 0, PYRE_MODE_SPECTRAL = 1 } pyre_mode;
typedef enum pyre_quadrature { PYRE_QUADRATURE_EXACT = 0, PYRE_QUADRATURE_EQ5 = 1 } pyre_quadrature;

/* Options for create. Zero-initialise, then set struct_size = sizeof(pyre_options);
 * NULL strings and zero numbers mean the defaults shown. */
typedef struct pyre_options {
    uint32_t struct_size;
    pyre_mode mode;                 /* PYRE_MODE_RGB */
    const char* emission_grid;      /* "emission" */
    const char* density_grid;       /* "density" */
    const char* temperature_grid;   /* "temperature" (spectral) */
    double sigma_a_per_density;     /* <= 0: file metadata pyre:sigma_a_per_density, else 1 */
    double step_m;                  /* <= 0: automatic (half a voxel) */
    pyre_quadrature quadrature;     /* exact */
    int32_t band_count;             /* spectral: 0 = 16 */
    double lambda_min_nm;           /* spectral: 0 = 380 */
    double lambda_max_nm;           /* spectral: 0 = 780 */
    double min_transmittance;       /* < 0: never stop early; 0: default 1e-4 */
} pyre_options;

/* What create reports. Pointers stay valid until destroy. */
typedef struct pyre_volume_info {
    double bounds_min[3], bounds_max[3]; /* world box of the medium (m) */
    double voxel_size_m;
    double auto_step_m;                  /* the step used when options.step_m <= 0 */
    double step_m;                       /* the step integrate() uses */
    int32_t channel_count;               /* channel 0: "sigma_a"; then emission channels */
    const char* const* channel_names;    /* channel_count names */
    const char* colour_space;            /* of rgb emission; "" when unknown */
} pyre_volume_info;

/* An interval of a ray where the volume has data, with its maximum σa (majorant). */
typedef struct pyre_interval {
    double t0, t1;
    float max_sigma_a;
} pyre_interval;

typedef struct pyre_volume pyre_volume;

typedef struct pyre_api {
    uint32_t abi_version; /* PYRE_ABI_VERSION */
    uint32_t struct_size; /* sizeof(pyre_api) of the plugin */
    const char* plugin_version;

    /* Opens `vdb_path`. On success *out is the volume and *info describes it. On
     * failure *out is NULL and, when error is non-NULL, a message naming the file,
     * grid or option is copied into error[error_size]. */
    pyre_status (*create)(const char* vdb_path, const pyre_options* options, pyre_volume** out,
                          pyre_volume_info* info, char* error, size_t error_size);
    void (*destroy)(pyre_volume* volume);

    /* The channel called `name`, or -1. */
    int32_t (*channel_index)(const pyre_volume* volume, const char* name);

    /* Intervals of [t_min, t_max] along origin + t·direction (direction need not be
     * unit; t is in its units) with data, front to back. Writes up to `capacity`
     * intervals and the total count to *count (which may exceed capacity). */
    pyre_status (*ray_extents)(const pyre_volume* volume, const double origin[3],
                               const double direction[3], double t_min, double t_max,
                               pyre_interval* out, size_t capacity, size_t* count);

    /* All channels (channel_count floats) at a world point; zero outside the box. */
    pyre_status (*sample)(const pyre_volume* volume, const double point[3], float* values);
    /* Channel `channel` at n points (xyz interleaved, doubles) into values[n]. */
    pyre_status (*sample_batch)(const pyre_volume* volume, int32_t channel, size_t n,
                                const double* points, float* values);
    /* Bounds on channel `channel` over every sample inside the world box [lo, hi]. */
    pyre_status (*value_range)(const pyre_volume* volume, int32_t channel, const double lo[3],
                               const double hi[3], float* min_value, float* max_value);

    /* Runs the marcher along origin + t·direction for t in [t0, t1] (t in metres
     * after normalising direction), with the step lattice shifted by `jitter` in
     * (0, 1] (1: none). Writes channel_count − 1 radiance values and the
     * transmittance. */
    pyre_status (*integrate)(const pyre_volume* volume, const double origin[3],
                             const double direction[3], double t0, double t1, double jitter,
                             float* radiance, float* transmittance);

    /* The message of the last failed call on this thread ("" if none). */
    const char* (*last_error)(void);
} pyre_api;

/* The function table for ABI `abi_version`, or NULL when it is not provided. */
PYRE_EXPORT const pyre_api* pyre_plugin_api(uint32_t abi_version);

typedef const pyre_api* (*pyre_plugin_api_fn)(uint32_t abi_version);

#ifdef __cplusplus
}
#endif

#endif /* PYRE_PYRE_H */
