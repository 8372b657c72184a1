# Run inside Blender 3.4 (tests/blender/test_blender_cycles.cpp):
#   blender -b --factory-startup -noaudio --python importer_checks.py -- ADDON_ZIP SEQ_DIR NO_EMISSION.vdb
# The add-on's importer on a pyre sequence (SEQ_DIR/fire.0001.vdb ... fire.0003.vdb) and
# on a file without an `emission` grid. Prints "CHECK name ok|FAIL detail" lines and
# "CHECKS DONE"; the caller asserts that none failed.
import math
import os
import sys

import bpy

argv = sys.argv[sys.argv.index("--") + 1:]
addon_zip, seq_dir, no_emission = argv[0:3]
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from blender_checks import check, done, fresh_blender_with_addon  # noqa: E402

scene = fresh_blender_with_addon(addon_zip)

# A sequence: frame 2 of the scene reads file 2.
result = bpy.ops.import_scene.pyre_vdb(filepath=os.path.join(seq_dir, "fire.0002.vdb"), exposure_ev=-8.0)
check("sequence imported", result == {"FINISHED"}, result)
obj = scene.objects[0]
vol = obj.data
check("is a sequence", vol.is_sequence)
check("frame range", (scene.frame_start, scene.frame_end) == (1, 3), (scene.frame_start, scene.frame_end))
for f in (1, 2, 3):
    scene.frame_set(f)
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    evaluated.grids.load()
    path = evaluated.grids.frame_filepath
    check(f"frame {f} reads fire.{f:04d}.vdb", path.endswith(f"fire.{f:04d}.vdb"), path)
grids = {g.name for g in evaluated.grids}
check("grids", {"emission", "density", "temperature", "vel"} <= grids, sorted(grids))
check("velocity grid", vol.velocity_grid == "vel" and vol.velocity_unit == "SECOND",
      (vol.velocity_grid, vol.velocity_unit))
check("full precision, no clipping", vol.render.precision == "FULL" and vol.render.clipping == 0.0,
      (vol.render.precision, vol.render.clipping))
# The placement: rotation +90 deg about X after -1/2 voxel in file space.
h = obj["pyre_voxel_size_m"]
m = obj.matrix_world
check("voxel size", abs(h - 1.0 / 64.0) < 1e-9, h)
check("y-up to z-up", abs(m[2][1] - 1.0) < 1e-9 and abs(m[1][2] + 1.0) < 1e-9, m)
check("-1/2 voxel", abs(m[0][3] + 0.5 * h) < 1e-9 and abs(m[1][3] - 0.5 * h) < 1e-9 and abs(m[2][3] + 0.5 * h) < 1e-9,
      m.translation)
nodes = obj.data.materials[0].node_tree.nodes
strength = nodes["pyre emission"].inputs["Strength"].default_value
check("strength 2^EV / emission_scale", abs(strength - 2.0 ** -8.0 / obj["pyre_emission_scale"]) < 1e-12, strength)
check("absorption absorbs", tuple(nodes["Volume Absorption"].inputs["Color"].default_value)[:3] == (0.0, 0.0, 0.0))
check("emission_core wired", any(n.bl_idname == "ShaderNodeAttribute" and n.attribute_name == "emission_core"
                                 for n in nodes))

# A file without `emission`: refused, naming the file and what to do; nothing imported.
before = len(scene.objects)
try:
    result = bpy.ops.import_scene.pyre_vdb(filepath=no_emission, sequence=False)
    check("no emission refused", result == {"CANCELLED"}, result)
except RuntimeError as e:  # an operator's ERROR report raises in background mode
    message = str(e)
    check("no emission refused", "no 'emission' grid" in message and no_emission in message and "pyre bake" in message,
          message)
check("nothing imported", len(scene.objects) == before, len(scene.objects))
done()
