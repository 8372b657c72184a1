# Peer benchmark: Blender's fluid solver (Mantaflow) simulating fire+smoke, headless.
# Adapted for pyre's benchmark (scripts/bench.sh simulate) from the project's reference
# peer script; additions: the solver settings that matter for a fair comparison (CFL
# number, sub-step bounds) and the peak resident memory are printed with the timing.
#
#   apt-get install -y blender
#   blender -b --factory-startup -noaudio --python mantaflow_fire.py -- NX NY_UP NZ FRAMES [FPS] [DX_M]
#
# The domain is NX x NZ x NY_UP cells in Blender's z-up world (pass the project's own
# x, y(up), z cell counts; the longest side is Mantaflow's "resolution_max").  A sphere
# emitter of fire+smoke sits near the floor.  DX_M is the cell size in metres
# (default 1/32 m: 64 cells span 2 m); Blender units are metres.  The last line printed is one JSON object:
#   {"peer":"mantaflow","cells":[nx,ny,nz],"frames":F,"fps":24,"wall_s":...,
#    "s_per_frame":...,"s_per_sim_second":...,"max_flame":...,"cfl":...,
#    "timesteps_min":...,"timesteps_max":...,"peak_rss_MiB":...}
# Timings count only the simulation (frame stepping), not Blender's start-up.
import bpy, sys, time, json, resource

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
nx, ny, nz = (int(a) for a in argv[:3]) if len(argv) >= 3 else (64, 128, 64)
frames = int(argv[3]) if len(argv) > 3 else 48
fps = int(argv[4]) if len(argv) > 4 else 24
dx = float(argv[5]) if len(argv) > 5 else 1.0 / 32

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = fps
scene.frame_start, scene.frame_end = 1, frames

# Domain box in metres: Blender z is the project's y (up).
sx, sy, sz = nx * dx, nz * dx, ny * dx
bpy.ops.mesh.primitive_cube_add(size=1, location=(0, 0, sz / 2))
dom = bpy.context.object
dom.scale = (sx, sy, sz)
bpy.ops.object.transform_apply(scale=True)
ds = dom.modifiers.new("Fluid", 'FLUID')
ds.fluid_type = 'DOMAIN'
d = ds.domain_settings
d.domain_type = 'GAS'
d.resolution_max = max(nx, ny, nz)
d.use_adaptive_domain = False
d.cache_type = 'REPLAY'          # simulate while frames are stepped, no bake operator

bpy.ops.mesh.primitive_uv_sphere_add(radius=0.12 * min(sx, sy), location=(0, 0, 0.1 * sz))
src = bpy.context.object
fl = src.modifiers.new("Fluid", 'FLUID')
fl.fluid_type = 'FLOW'
f = fl.flow_settings
f.flow_type = 'BOTH'
f.flow_behavior = 'INFLOW'
f.fuel_amount = 1.0

t0 = time.perf_counter()
for fr in range(1, frames + 1):
    scene.frame_set(fr)
wall = time.perf_counter() - t0

dg = bpy.context.evaluated_depsgraph_get()
ev = dom.evaluated_get(dg).modifiers["Fluid"].domain_settings
res = list(ev.domain_resolution)
flame = list(ev.flame_grid)
print(json.dumps({
    "peer": "mantaflow", "blender": bpy.app.version_string,
    "cells": [res[0], res[2], res[1]], "dx_m": dx, "frames": frames, "fps": fps,
    "wall_s": round(wall, 3), "s_per_frame": round(wall / frames, 4),
    "s_per_sim_second": round(wall / (frames / fps), 3),
    "max_flame": round(max(flame) if flame else 0.0, 4),
    # Mantaflow's adaptive time stepping: sub-steps per frame lie in [timesteps_min,
    # timesteps_max], chosen from cfl_condition; Blender does not expose the count.
    "cfl": d.cfl_condition, "timesteps_min": d.timesteps_min, "timesteps_max": d.timesteps_max,
    "peak_rss_MiB": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1)}))
