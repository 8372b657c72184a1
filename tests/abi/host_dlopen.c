/* A minimal renderer host that uses pyre only through its C ABI: dlopen() the plugin,
 * fetch version 2's function table, open a volume, build camera rays itself (pinhole, Eq. 6
 * conventions of docs/render.md) and ask the plugin to integrate each one.
 *
 * usage: host_dlopen PLUGIN.so VOLUME.vdb WIDTH HEIGHT EX EY EZ LX LY LZ UX UY UZ FOV_DEG OUT.raw
 * OUT.raw: int32 width, height, channels, then float radiance, rows top to bottom.
 * Exit status: 0 on success, the plugin's status code or 20+ for host failures. */
#include "pyre/pyre.h"

#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static void sub(const double a[3], const double b[3], double out[3]) {
    for (int k = 0; k < 3; ++k) out[k] = a[k] - b[k];
}
static void cross3(const double a[3], const double b[3], double out[3]) {
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}
static void normalize3(double v[3]) {
    const double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int k = 0; k < 3; ++k) v[k] /= n;
}

int main(int argc, char** argv) {
    if (argc != 16) {
        fprintf(stderr, "usage: %s PLUGIN VOLUME W H EX EY EZ LX LY LZ UX UY UZ FOV OUT\n", argv[0]);
        return 20;
    }
    void* lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "host: dlopen failed: %s\n", dlerror());
        return 21;
    }
    pyre_plugin_api_fn entry = (pyre_plugin_api_fn)dlsym(lib, "pyre_plugin_api");
    if (!entry) {
        fprintf(stderr, "host: no pyre_plugin_api symbol\n");
        return 22;
    }
    const pyre_api2* api = pyre_api2_from(entry(PYRE_ABI_VERSION_2));
    if (!api || api->struct_size < sizeof(pyre_api2)) {
        fprintf(stderr, "host: ABI version %u not provided\n", PYRE_ABI_VERSION_2);
        return 23;
    }
    const int width = atoi(argv[3]), height = atoi(argv[4]);
    double eye[3], look[3], up[3];
    for (int k = 0; k < 3; ++k) {
        eye[k] = atof(argv[5 + k]);
        look[k] = atof(argv[8 + k]);
        up[k] = atof(argv[11 + k]);
    }
    const double fov_deg = atof(argv[14]);

    pyre_options2 options = {0};
    options.struct_size = sizeof(options);
    options.min_transmittance = 1e-4;
    pyre_volume* volume = NULL;
    pyre_volume_info2 info = {0};
    info.struct_size = sizeof(info);
    char error[512];
    const int32_t status = api->create(argv[2], &options, &volume, &info, error, sizeof error);
    if (status != PYRE_OK) {
        fprintf(stderr, "host: create failed (%d): %s\n", (int)status, error);
        return (int)status;
    }
    const int channels = info.channel_count - 1;
    float* image = (float*)calloc((size_t)width * height * channels, sizeof(float));

    double f[3], r[3], u[3];
    sub(look, eye, f);
    normalize3(f);
    cross3(f, up, r);
    normalize3(r);
    cross3(r, f, u);
    const double tx = tan(0.5 * fov_deg * 3.14159265358979323846 / 180.0);
    const double ty = tx * height / width;
    int failed = 0;
#pragma omp parallel for schedule(dynamic, 4)
    for (int j = 0; j < height; ++j)
        for (int i = 0; i < width; ++i) {
            const double su = 2.0 * (i + 0.5) / width - 1.0, sv = 1.0 - 2.0 * (j + 0.5) / height;
            double d[3];
            for (int k = 0; k < 3; ++k) d[k] = f[k] + su * tx * r[k] + sv * ty * u[k];
            float T;
            if (api->integrate(volume, eye, d, 0.0, INFINITY, 1.0,
                               image + ((size_t)j * width + i) * channels, &T) != PYRE_OK)
                failed = 1;
        }
    if (failed) {
        fprintf(stderr, "host: integrate failed: %s\n", api->last_error());
        return 24;
    }
    FILE* out = fopen(argv[15], "wb");
    if (!out) return 25;
    const int header[3] = {width, height, channels};
    fwrite(header, sizeof(int), 3, out);
    fwrite(image, sizeof(float), (size_t)width * height * channels, out);
    fclose(out);
    free(image);
    api->destroy(volume);
    dlclose(lib);
    return 0;
}
