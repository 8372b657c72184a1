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

import bpy
from mathutils import Matrix, Vector

argv = sys.argv[sys.argv.index("--") + 1:]
addon_zip, frame, pyre_exr, out_dir = argv[0:4]
eye = Vector([float(v) for v in argv[4].split(",")])
look_at = Vector([float(v) for v in argv[5].split(",")])
fov_deg, width, height, samples = float(argv[6]), int(argv[7]), int(argv[8]), int(argv[9])
engine = argv[10] if len(argv) > 10 else "CYCLES"

bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.preferences.addon_install(filepath=addon_zip, overwrite=True)
bpy.ops.preferences.addon_enable(module="pyre_blender")
scene = bpy.context.scene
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
bpy.ops.render.render(write_still=True)


def luminance_rows(path):
    img = bpy.data.images.load(path, check_existing=False)
    img.colorspace_settings.name = "Non-Color"  # raw linear values, no view
    px = img.pixels[:]
    w, h = img.size
    # Blender's pixels are bottom row first: flip to top row first, as pyre's rays.
    rows = []
    for j in range(h - 1, -1, -1):
        base = 4 * w * j
        rows.append([0.2126 * px[base + 4 * i] + 0.7152 * px[base + 4 * i + 1] + 0.0722 * px[base + 4 * i + 2]
                     for i in range(w)])
    return rows


Yc, Yp = luminance_rows(cycles_exr), luminance_rows(pyre_exr)

# Rays that leave the domain through its floor (y = domain_min.y in file space).
sys.path.insert(0, os.path.join(bpy.utils.user_resource("SCRIPTS"), "addons"))
from pyre_blender.vdb_metadata import read_vdb_metadata  # noqa: E402

file_meta, _ = read_vdb_metadata(frame)
has_domain = "pyre:domain_min_m" in file_meta
if has_domain:
    lo, hi = Vector(file_meta["pyre:domain_min_m"]), Vector(file_meta["pyre:domain_max_m"])
forward = (look_at - eye).normalized()
right = forward.cross(Vector((0.0, 1.0, 0.0))).normalized()
up = right.cross(forward)
tan_h = math.tan(math.radians(fov_deg) / 2.0)


def leaves_through_floor(i, j):
    if not has_domain:
        return False
    x = (2.0 * (i + 0.5) / width - 1.0) * tan_h
    y = (1.0 - 2.0 * (j + 0.5) / height) * tan_h * height / width
    d = forward + x * right + y * up
    t_exit, face = math.inf, None
    for a in range(3):
        if abs(d[a]) < 1e-12:
            continue
        t = ((hi[a] if d[a] > 0 else lo[a]) - eye[a]) / d[a]
        if t < t_exit:
            t_exit, face = t, (a, d[a] > 0)
    return face == (1, False)


peak = max(max(r) for r in Yp)
errors, errors_off_floor = [], []
for j in range(height):
    for i in range(width):
        p = Yp[j][i]
        if p <= 0.01 * peak:
            continue
        e = abs(Yc[j][i] - p) / p
        errors.append(e)
        if not leaves_through_floor(i, j):
            errors_off_floor.append(e)
print("RESULT " + json.dumps({
    "blender": bpy.app.version_string, "engine": engine, "samples": samples, "lit_pixels": len(errors),
    "max_relative_error": max(errors) if errors else 0.0,
    "lit_pixels_off_floor": len(errors_off_floor),
    "mean_relative_error": sum(errors) / max(len(errors), 1),
    "mean_relative_error_off_floor": sum(errors_off_floor) / max(len(errors_off_floor), 1),
    "peak_luminance_pyre": peak, "peak_luminance_cycles": max(max(r) for r in Yc),
    "sum_ratio_cycles_over_pyre": sum(map(sum, Yc)) / sum(map(sum, Yp))}))
