"""libpyre.so's C ABI (plugin/include/pyre/pyre.h, version 2) through ctypes.

Only what the render engine needs: create, destroy, integrate_batch and last_error.
The library is found, in order, at the add-on's preference "libpyre.so", at
$PYRE_LIBRARY, beside the `pyre` executable on $PATH (its folder, ../lib, ../plugin:
a build tree keeps it in build/plugin/), or by the dynamic loader's own search.
"""

import ctypes
import ctypes.util
import os
import shutil

ABI_VERSION_2 = 2


class LibpyreError(Exception):
    """libpyre.so is missing, too old, or a call failed; the message says which and why."""


class Options2(ctypes.Structure):
    _fields_ = [("struct_size", ctypes.c_uint32), ("mode", ctypes.c_int32),
                ("emission_grid", ctypes.c_char_p), ("density_grid", ctypes.c_char_p),
                ("temperature_grid", ctypes.c_char_p), ("sigma_a_per_density", ctypes.c_double),
                ("step_m", ctypes.c_double), ("quadrature", ctypes.c_int32), ("band_count", ctypes.c_int32),
                ("lambda_min_nm", ctypes.c_double), ("lambda_max_nm", ctypes.c_double),
                ("min_transmittance", ctypes.c_double)]


class VolumeInfo2(ctypes.Structure):
    _fields_ = [("struct_size", ctypes.c_uint32), ("channel_count", ctypes.c_int32),
                ("bounds_min", ctypes.c_double * 3), ("bounds_max", ctypes.c_double * 3),
                ("voxel_size_m", ctypes.c_double), ("auto_step_m", ctypes.c_double), ("step_m", ctypes.c_double),
                ("channel_names", ctypes.POINTER(ctypes.c_char_p)), ("colour_space", ctypes.c_char_p)]


_p = ctypes.c_void_p
_dp = ctypes.POINTER(ctypes.c_double)
_fp = ctypes.POINTER(ctypes.c_float)
_CREATE = ctypes.CFUNCTYPE(ctypes.c_int32, ctypes.c_char_p, ctypes.POINTER(Options2), ctypes.POINTER(_p),
                           ctypes.POINTER(VolumeInfo2), ctypes.c_char_p, ctypes.c_size_t)
_DESTROY = ctypes.CFUNCTYPE(None, _p)
_LAST_ERROR = ctypes.CFUNCTYPE(ctypes.c_char_p)
_INTEGRATE_BATCH = ctypes.CFUNCTYPE(ctypes.c_int32, _p, ctypes.c_size_t, _dp, _dp, ctypes.c_double, ctypes.c_double,
                                    _dp, ctypes.c_int32, _fp, _fp)


class Api2(ctypes.Structure):
    _fields_ = [("abi_version", ctypes.c_uint32), ("struct_size", ctypes.c_uint32),
                ("plugin_version", ctypes.c_char_p), ("create", _CREATE), ("destroy", _DESTROY),
                ("channel_index", _p), ("ray_extents", _p), ("sample", _p), ("sample_batch", _p),
                ("value_range", _p), ("integrate", _p), ("last_error", _LAST_ERROR),
                ("integrate_batch", _INTEGRATE_BATCH)]


def find_library(preference=""):
    """The path of libpyre.so to load (see the module's note), or None. A preference or
    $PYRE_LIBRARY that names no file is an error naming it, not a reason to look on."""
    for given, what in ((preference, "the add-on's preference"), (os.environ.get("PYRE_LIBRARY", ""), "$PYRE_LIBRARY")):
        if given:
            if not os.path.isfile(given):
                raise LibpyreError(f"{given}: no such file ({what} names it as libpyre.so)")
            return os.path.abspath(given)
    candidates = []
    exe = shutil.which("pyre")
    if exe:
        here = os.path.dirname(os.path.realpath(exe))
        candidates += [os.path.join(here, "libpyre.so"), os.path.join(here, "..", "lib", "libpyre.so"),
                       os.path.join(here, "..", "plugin", "libpyre.so")]
    for c in candidates:
        if c and os.path.isfile(c):
            return os.path.abspath(c)
    return ctypes.util.find_library("pyre")


class Library:
    """libpyre.so's version 2 table."""

    def __init__(self, path):
        if not path:
            raise LibpyreError("libpyre.so not found: set the pyre add-on's preference, or $PYRE_LIBRARY, "
                               "or put the `pyre` executable's folder on $PATH")
        try:
            self._dll = ctypes.CDLL(path)
        except OSError as e:
            raise LibpyreError(f"{path}: cannot load ({e})") from e
        entry = self._dll.pyre_plugin_api
        entry.restype = ctypes.POINTER(Api2)
        entry.argtypes = [ctypes.c_uint32]
        table = entry(ABI_VERSION_2)
        if not table or table.contents.abi_version != ABI_VERSION_2:
            raise LibpyreError(f"{path}: no ABI version 2 table")
        needed = Api2.integrate_batch.offset + ctypes.sizeof(_INTEGRATE_BATCH)
        if table.contents.struct_size < needed:
            raise LibpyreError(f"{path}: ABI version 2 without integrate_batch (pyre {self.version(table)} is "
                               "older than this add-on)")
        self.api = table.contents
        self.path = path

    @staticmethod
    def version(table):
        return (table.contents.plugin_version or b"?").decode()


class Volume:
    """A pyre volume opened from a VDB file (the file's own units and conventions)."""

    def __init__(self, library, vdb_path):
        self.library = library
        api = library.api
        options = Options2()
        options.struct_size = ctypes.sizeof(Options2)
        self.info = VolumeInfo2()
        self.info.struct_size = ctypes.sizeof(VolumeInfo2)
        handle = _p()
        error = ctypes.create_string_buffer(1024)
        status = api.create(vdb_path.encode(), ctypes.byref(options), ctypes.byref(handle), ctypes.byref(self.info),
                            error, len(error))
        if status != 0:
            raise LibpyreError(error.value.decode("utf-8", "replace") or f"{vdb_path}: create failed ({status})")
        self.handle = handle
        self.emission_channels = self.info.channel_count - 1

    def integrate(self, origins, directions, radiance, transmittance, threads=0):
        """origins, directions: float64 arrays (n, 3), C-contiguous; radiance: float32
        (n, emission_channels); transmittance: float32 (n,). Filled in place."""
        n = origins.shape[0]
        status = self.library.api.integrate_batch(
            self.handle, n, origins.ctypes.data_as(_dp), directions.ctypes.data_as(_dp), 0.0, 1e30, None, threads,
            radiance.ctypes.data_as(_fp), transmittance.ctypes.data_as(_fp))
        if status != 0:
            raise LibpyreError(self.library.api.last_error().decode("utf-8", "replace"))

    def close(self):
        if self.handle:
            self.library.api.destroy(self.handle)
            self.handle = None

    def __del__(self):
        self.close()
