/* pyre's render-stage plugin: a versioned C ABI over the emission–absorption medium
 * and the ray marcher of Nilsson & Kinner 2013 (docs/render.md).
 *
 * One exported symbol, pyre_plugin_api(version), returns a table of functions. The
 * shape is the one production renderers use for volume plugins (Arnold's volume API,
 * RenderMan's ImplicitField): create a volume from a VDB file, ask for its bounds,
 * channels and ray intervals with majorants, sample it, or let the plugin integrate
 * a ray. No C++ types, STL containers or exceptions cross this boundary; errors come
 * back as status codes with a message.
 *
 * Versions: pyre_plugin_api(2) returns a pyre_api2 table (read it with pyre_api2_from);
 * pyre_plugin_api(1) still returns version 1's pyre_api table, unchanged, for hosts
 * built against it. Version 2's structs all begin with struct_size and hold only
 * fixed-width integers (no enums, whose size is the compiler's choice); entries
 * appended to pyre_api2 later lie beyond the struct_size of older plugins.
 *
 * Threads: create may run on several threads at once (each call builds its own
 * volume; the shared caches inside are locked). Every other function may be called
 * from many threads at once on the same volume, except destroy, which must be the
 * last call on its volume.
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

#define PYRE_ABI_VERSION_1 1u
#define PYRE_ABI_VERSION_2 2u
#define PYRE_ABI_VERSION PYRE_ABI_VERSION_2 /* the newest */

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

/* ---- Version 1 (kept unchanged) ------------------------------------------------- */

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

/* What create reports. Pointers stay valid until destroy. (No struct_size: version 2
 * has one.) */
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
    uint32_t abi_version; /* PYRE_ABI_VERSION_1 */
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

    /* Runs the marcher along origin + t·direction for t in [t0, t1] (t in the units
     * of direction, as for ray_extents: with a unit direction, metres), with the step
     * lattice shifted by `jitter` in (0, 1] (1: none). Writes channel_count − 1
     * radiance values and the transmittance. */
    pyre_status (*integrate)(const pyre_volume* volume, const double origin[3],
                             const double direction[3], double t0, double t1, double jitter,
                             float* radiance, float* transmittance);

    /* The message of the last failed call on this thread ("" if none). */
    const char* (*last_error)(void);
} pyre_api;

/* ---- Version 2 ------------------------------------------------------------------ */

/* Options for create. Zero-initialise, then set struct_size = sizeof(pyre_options2);
 * NULL strings and zero numbers mean the defaults shown. The meanings are version 1's. */
typedef struct pyre_options2 {
    uint32_t struct_size;           /* sizeof(pyre_options2) */
    int32_t mode;                   /* PYRE_MODE_RGB (0) or PYRE_MODE_SPECTRAL (1) */
    const char* emission_grid;      /* "emission" */
    const char* density_grid;       /* "density" */
    const char* temperature_grid;   /* "temperature" (spectral) */
    double sigma_a_per_density;     /* <= 0: file metadata pyre:sigma_a_per_density, else 1 */
    double step_m;                  /* <= 0: automatic (half a voxel) */
    int32_t quadrature;             /* PYRE_QUADRATURE_EXACT (0) or PYRE_QUADRATURE_EQ5 (1) */
    int32_t band_count;             /* spectral: 0 = 16 */
    double lambda_min_nm;           /* spectral: 0 = 380 */
    double lambda_max_nm;           /* spectral: 0 = 780 */
    double min_transmittance;       /* < 0: never stop early; 0: default 1e-4 */
    int32_t layout;                 /* PYRE_LAYOUT_AUTO (0), _DENSE (1) or _SPARSE (2): how the
                                       volume is held (docs/render.md, "Layouts"); the same
                                       answers either way */
} pyre_options2;

typedef enum pyre_layout { PYRE_LAYOUT_AUTO = 0, PYRE_LAYOUT_DENSE = 1, PYRE_LAYOUT_SPARSE = 2 } pyre_layout;

/* What create reports. The host sets struct_size = sizeof(pyre_volume_info2); the
 * plugin writes no field beyond it. Pointers stay valid until destroy. */
typedef struct pyre_volume_info2 {
    uint32_t struct_size;
    int32_t channel_count;               /* channel 0: "sigma_a"; then emission channels */
    double bounds_min[3], bounds_max[3]; /* world box of the medium (m) */
    double voxel_size_m;
    double auto_step_m;                  /* the step used when options.step_m <= 0 */
    double step_m;                       /* the step integrate() uses */
    const char* const* channel_names;    /* channel_count names */
    const char* colour_space;            /* of rgb emission; "" when unknown */
    int32_t layout;                      /* PYRE_LAYOUT_DENSE or PYRE_LAYOUT_SPARSE: the one chosen */
} pyre_volume_info2;

/* Version 2's table. Functions return a pyre_status value as int32_t. Arguments, units
 * and errors are version 1's; create takes and fills the version 2 structs. */
typedef struct pyre_api2 {
    uint32_t abi_version; /* PYRE_ABI_VERSION_2 */
    uint32_t struct_size; /* sizeof(pyre_api2) of the plugin */
    const char* plugin_version;

    int32_t (*create)(const char* vdb_path, const pyre_options2* options, pyre_volume** out,
                      pyre_volume_info2* info, char* error, size_t error_size);
    void (*destroy)(pyre_volume* volume);
    int32_t (*channel_index)(const pyre_volume* volume, const char* name);
    int32_t (*ray_extents)(const pyre_volume* volume, const double origin[3], const double direction[3],
                           double t_min, double t_max, pyre_interval* out, size_t capacity, size_t* count);
    int32_t (*sample)(const pyre_volume* volume, const double point[3], float* values);
    int32_t (*sample_batch)(const pyre_volume* volume, int32_t channel, size_t n, const double* points,
                            float* values);
    int32_t (*value_range)(const pyre_volume* volume, int32_t channel, const double lo[3], const double hi[3],
                           float* min_value, float* max_value);
    int32_t (*integrate)(const pyre_volume* volume, const double origin[3], const double direction[3],
                         double t0, double t1, double jitter, float* radiance, float* transmittance);
    const char* (*last_error)(void);

    /* Appended for hosts that render whole images (Blender's pyre engine): integrate
     * for n rays in one call, on `threads` threads inside the plugin (0: all cores).
     * origins and directions hold 3n doubles (xyz per ray); every ray runs over
     * [t0, t1] in the units of its direction, as integrate's; jitters holds n values in
     * (0, 1], or is NULL for none. Writes (channel_count − 1)·n radiance values (ray by
     * ray) and, when transmittance is non-NULL, n transmittances: each ray exactly as
     * integrate would. A bad ray (a zero or non-finite direction, a jitter out of range)
     * fails the call before any ray is integrated, naming its index. Present when the
     * table's struct_size reaches past it. */
    int32_t (*integrate_batch)(const pyre_volume* volume, size_t n, const double* origins,
                               const double* directions, double t0, double t1, const double* jitters,
                               int32_t threads, float* radiance, float* transmittance);
} pyre_api2;

/* The function table for ABI `abi_version` (1: a pyre_api, 2: a pyre_api2, read with
 * pyre_api2_from), or NULL when it is not provided. */
PYRE_EXPORT const pyre_api* pyre_plugin_api(uint32_t abi_version);

typedef const pyre_api* (*pyre_plugin_api_fn)(uint32_t abi_version);

/* pyre_plugin_api(2)'s table as what it is; NULL unless it is version 2's. */
static inline const pyre_api2* pyre_api2_from(const pyre_api* table) {
    return table && table->abi_version == PYRE_ABI_VERSION_2 ? (const pyre_api2*)(const void*)table : NULL;
}

#ifdef __cplusplus
}
#endif

#endif /* PYRE_PYRE_H */
