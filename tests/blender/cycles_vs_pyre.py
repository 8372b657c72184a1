# Run inside Blender 3.4 (tests/blender/test_blender.sh):
#   blender -b --factory-startup -noaudio --python cycles_vs_pyre.py -- \
#       ADDON_ZIP FRAME.vdb PYRE.exr OUT_DIR EYE LOOK_AT FOV W H SAMPLES [ENGINE]
# Installs the pyre add-on from ADDON_ZIP into Blender's user scripts (the caller points
# BLENDER_USER_SCRIPTS and BLENDER_USER_CONFIG at a temporary directory), imports
# FRAME.vdb with it, renders it with ENGINE (CYCLES, the default, or PYRE: the add-on's
# engine, libpyre.so from $PYRE_LIBRARY) through the camera `pyre render` used for
# PYRE.exr (EYE, LOOK_AT in pyre's y-up file space, horizontal FOV in degrees), and
# compares the linear images: the mean relative error of the luminance over pixels
# above 1 % of the peak, over all of them and over those whose rays do not leave the
# domain through its floor, and the largest. Prints one line "RESULT {json}"; exit 0
# either way (the caller asserts).
import json
import math
import os
import sys

import time

import bpy
import numpy as np
from mathutils import Matrix, Vector

argv = sys.argv[sys.argv.index("--") + 1:]
addon_zip, frame, pyre_exr, out_dir = argv[0:4]
eye = Vector([float(v) for v in argv[4].split(",")])
look_at = Vector([float(v) for v in argv[5].split(",")])
fov_deg, width, height, samples = float(argv[6]), int(argv[7]), int(argv[8]), int(argv[9])
engine = argv[10] if len(argv) > 10 else "CYCLES"

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from blender_checks import fresh_blender_with_addon  # noqa: E402

scene = fresh_blender_with_addon(addon_zip)
bpy.ops.import_scene.pyre_vdb(filepath=frame, sequence=False, exposure_ev=0.0)
obj = bpy.context.scene.objects[0]
# The EXR of `pyre render` holds the file's own units (physical x pyre:emission_scale):
# strength 1 (the importer's EV 0 is physical units, 1 / pyre:emission_scale).
obj.data.materials[0].node_tree.nodes["pyre emission"].inputs["Strength"].default_value = 1.0

# The camera: pyre's file space is y-up, Blender's z-up (the importer's rotation).
to_blender = Matrix.Rotation(math.radians(90.0), 4, "X")
cam_data = bpy.data.cameras.new("pyre camera")
cam_data.sensor_fit = "HORIZONTAL"
cam_data.angle = math.radians(fov_deg)
cam_data.clip_start = 1e-3
cam_data.clip_end = 1e3
cam = bpy.data.objects.new("pyre camera", cam_data)
scene.collection.objects.link(cam)
scene.camera = cam
eye_b, look_b = to_blender @ eye, to_blender @ look_at
cam.matrix_world = Matrix.Translation(eye_b) @ (look_b - eye_b).to_track_quat("-Z", "Y").to_matrix().to_4x4()

scene.render.engine = engine
scene.cycles.device = "CPU"
scene.cycles.samples = samples
scene.cycles.seed = 1
scene.cycles.use_denoising = False
scene.cycles.use_adaptive_sampling = False
scene.cycles.filter_width = 0.01  # the pixel centre, as `pyre render` without --jitter
scene.cycles.max_bounces = 0
scene.render.resolution_x, scene.render.resolution_y = width, height
scene.render.resolution_percentage = 100
scene.render.image_settings.file_format = "OPEN_EXR"
scene.render.image_settings.color_depth = "32"
scene.view_settings.view_transform = "Standard"
scene.view_settings.exposure = 0.0
world = bpy.data.worlds.new("black")
world.color = (0.0, 0.0, 0.0)
scene.world = world
cycles_exr = os.path.join(out_dir, "blender_" + engine.lower() + ".exr")
scene.render.filepath = cycles_exr
# The engine's own render() time (the pyre engine), beside the whole render call's.
engine_seconds = []
if engine == "PYRE":
    import pyre_blender.engine as pyre_engine

    original = pyre_engine.PyreRenderEngine.render

    def timed_render(self, depsgraph):
        t = time.perf_counter()
        original(self, depsgraph)
        engine_seconds.append(time.perf_counter() - t)

    pyre_engine.PyreRenderEngine.render = timed_render
t_render = time.perf_counter()
bpy.ops.render.render(write_still=True)
render_s = time.perf_counter() - t_render


def luminance(path):
    """Linear luminance, (height, width), top row first as pyre's rays."""
    img = bpy.data.images.load(path, check_existing=False)
    img.colorspace_settings.name = "Non-Color"  # raw linear values, no view
    w, h = img.size
    px = np.empty(w * h * 4, dtype=np.float32)
    img.pixels.foreach_get(px)
    px = px.reshape(h, w, 4)[::-1]  # Blender's pixels are bottom row first
    return 0.2126 * px[..., 0].astype(np.float64) + 0.7152 * px[..., 1] + 0.0722 * px[..., 2]


Yc, Yp = luminance(cycles_exr), luminance(pyre_exr)

# Rays that leave the domain through its floor (y = domain_min.y in file space).
from pyre_blender.vdb_metadata import read_vdb_metadata  # noqa: E402

file_meta, _ = read_vdb_metadata(frame)
forward = np.array((look_at - eye).normalized())
right = np.cross(forward, (0.0, 1.0, 0.0))
right /= np.linalg.norm(right)
up = np.cross(right, forward)
tan_h = math.tan(math.radians(fov_deg) / 2.0)
floor = np.zeros((height, width), dtype=bool)
if "pyre:domain_min_m" in file_meta:
    lo, hi = np.array(file_meta["pyre:domain_min_m"]), np.array(file_meta["pyre:domain_max_m"])
    x = (2.0 * (np.arange(width) + 0.5) / width - 1.0) * tan_h
    y = (1.0 - 2.0 * (np.arange(height) + 0.5) / height) * tan_h * height / width
    d = forward + x[None, :, None] * right + y[:, None, None] * up  # (height, width, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(d > 0, hi - np.array(eye), lo - np.array(eye)) / d
    t = np.where(np.abs(d) < 1e-12, np.inf, t)
    floor = (np.argmin(t, axis=2) == 1) & (d[..., 1] < 0)

peak = float(Yp.max())
lit = Yp > 0.01 * peak
err = np.abs(Yc - Yp)[lit] / Yp[lit]
err_off = (np.abs(Yc - Yp) / np.where(lit, Yp, 1.0))[lit & ~floor]
extra = {}
if engine == "PYRE":
    # The engine follows the material's strength (the importer's 2^EV / emission_scale)
    # and, with Film > Transparent, writes alpha = 1 - transmittance.
    nodes = obj.data.materials[0].node_tree.nodes
    nodes["pyre emission"].inputs["Strength"].default_value = 0.25
    scene.render.film_transparent = True
    quarter_exr = os.path.join(out_dir, "blender_pyre_quarter.exr")
    scene.render.filepath = quarter_exr
    bpy.ops.render.render(write_still=True)
    img = bpy.data.images.load(quarter_exr, check_existing=False)
    img.colorspace_settings.name = "Non-Color"
    px = np.empty(width * height * 4, dtype=np.float32)
    img.pixels.foreach_get(px)
    px = px.reshape(height, width, 4)[::-1]
    Yq = 0.2126 * px[..., 0].astype(np.float64) + 0.7152 * px[..., 1] + 0.0722 * px[..., 2]
    extra = {"quarter_strength_ratio": float(Yq.sum() / Yc.sum()), "alpha_max": float(px[..., 3].max()),
             "alpha_min": float(px[..., 3].min())}
print("RESULT " + json.dumps({**extra, 
    "blender": bpy.app.version_string, "engine": engine, "samples": samples, "lit_pixels": int(lit.sum()),
    "max_relative_error": float(err.max()) if err.size else 0.0,
    "lit_pixels_off_floor": int(err_off.size),
    "mean_relative_error": float(err.mean()) if err.size else 0.0,
    "mean_relative_error_off_floor": float(err_off.mean()) if err_off.size else 0.0,
    "peak_luminance_pyre": peak, "peak_luminance_cycles": float(Yc.max()),
    "sum_ratio_cycles_over_pyre": float(Yc.sum() / Yp.sum()),
    "render_s": render_s, "engine_render_s": engine_seconds[0] if engine_seconds else None}))
