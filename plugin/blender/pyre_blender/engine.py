"""The pyre render engine: Blender's camera, pyre's marcher (libpyre.so, C ABI version 2).

Renders the scene's first Volume object whose material is the importer's (it has the
"pyre emission" node) with pyre's emission-absorption marcher, exactly as `pyre render`
integrates the file, times the material's emission strength (as Cycles scales it), and
writes linear scene-referred radiance, with alpha = 1 - transmittance when Film >
Transparent is on (else 1, as Cycles), into the render result, so that Blender's colour management and
compositing apply. Volumes only: no surfaces, lights or world. Supported: perspective
cameras (every sensor fit, focal length, shift, clipping is ignored: pyre integrates
the whole ray), resolution and its percentage, border, the frame (sequences), the
object's transform. Not yet: several volumes at once, walls, spectral mode, motion blur.

Placement: Cycles draws voxel i of a grid over [i, i + 1) of the grid's index space
(then the object's matrix); pyre's file space puts voxel i's centre at index i. A world
point w is therefore the file point M^-1 w - G (1/2, 1/2, 1/2), M the object's matrix
and G the grid's index-to-object axes: the volume lies where Cycles shows the same
object, and a frame imported by the importer (moved by -1/2 voxel) renders in file
space, as `pyre render` does.
"""

import time

import bpy
import numpy as np
from mathutils import Matrix, Vector

from . import libpyre

ROWS_PER_BATCH = 16  # a frame's rows' worth of rays per call: progress and cancelling in between


def _pyre_volume_objects(depsgraph):
    out = []
    for inst in depsgraph.object_instances:
        obj = inst.object
        if obj.type != "VOLUME":
            continue
        mats = [m for m in obj.data.materials if m and m.node_tree and "pyre emission" in m.node_tree.nodes]
        if mats:
            out.append((obj, inst.matrix_world.copy()))
    return out


def _file_of(volume):
    grids = volume.grids
    grids.load()
    return grids.frame_filepath or bpy.path.abspath(volume.filepath)


def world_to_file(volume, matrix_world):
    """The affine map (4x4) from Blender world space to the VDB file's space (see above)."""
    grid = volume.grids.get("emission") or (volume.grids[0] if len(volume.grids) else None)
    half_voxel = Vector((0.0, 0.0, 0.0))
    if grid is not None:
        g = grid.matrix_object.to_3x3()
        half_voxel = g @ Vector((0.5, 0.5, 0.5))
    return Matrix.Translation(-half_voxel) @ matrix_world.inverted()


def camera_rays(scene, camera, to_file, x0, y0, w, h, W, H):
    """Origins and directions in the file's space (float64, (h*w, 3), rows bottom to top
    as in Blender's render result) through the centres of pixels [x0, x0+w) x
    [y0, y0+h) of a W x H frame; to_file maps Blender world space to the file's."""
    tr, br, bl, tl = [Vector(c) for c in camera.data.view_frame(scene=scene)]
    # Camera-local point bl + u (br - bl) + v (tl - bl) -> world -> file, as three vectors.
    m = to_file @ camera.matrix_world
    lin = m.to_3x3()
    c0, cu, cv = (np.array(lin @ v, dtype=np.float64) for v in (bl, br - bl, tl - bl))
    u = (np.arange(x0, x0 + w, dtype=np.float64) + 0.5) / W
    v = (np.arange(y0, y0 + h, dtype=np.float64) + 0.5) / H
    directions = np.empty((h, w, 3), dtype=np.float64)
    directions[...] = c0
    directions += u[None, :, None] * cu
    directions += v[:, None, None] * cv
    origins = np.empty((h * w, 3), dtype=np.float64)
    origins[...] = np.array(m.translation, dtype=np.float64)
    return origins, directions.reshape(-1, 3)


class PyreRenderEngine(bpy.types.RenderEngine):
    """Renders the scene's pyre volume with pyre's marcher (volumes only)."""

    bl_idname = "PYRE"
    bl_label = "pyre"
    bl_use_preview = False
    bl_use_postprocess = True

    _library = None
    _volumes = {}

    @classmethod
    def library(cls, context_prefs=None):
        if cls._library is None:
            pref = ""
            addon = bpy.context.preferences.addons.get(__package__)
            if addon is not None:
                pref = getattr(addon.preferences, "library_path", "")
            cls._library = libpyre.Library(libpyre.find_library(bpy.path.abspath(pref) if pref else ""))
        return cls._library

    def render(self, depsgraph):
        scene = depsgraph.scene
        r = scene.render
        W = int(r.resolution_x * r.resolution_percentage / 100)
        H = int(r.resolution_y * r.resolution_percentage / 100)
        x0, y0, w, h = 0, 0, W, H
        if r.use_border:
            x0, x1 = int(r.border_min_x * W), int(r.border_max_x * W)
            y0, y1 = int(r.border_min_y * H), int(r.border_max_y * H)
            w, h = max(x1 - x0, 0), max(y1 - y0, 0)
        result = self.begin_result(x0, y0, w, h)
        pixels = np.zeros((h * w, 4), dtype=np.float32)
        try:
            self._render_into(depsgraph, scene, x0, y0, w, h, W, H, pixels)
        except libpyre.LibpyreError as e:
            self.report({"ERROR"}, f"pyre: {e}")
        if not r.film_transparent:
            pixels[:, 3] = 1.0  # as Cycles: alpha 1 unless Film > Transparent
        # One copy of the (pixels, 4) array: a Python list of 4-lists would take seconds.
        result.layers[0].passes["Combined"].rect.foreach_set(pixels)
        self.end_result(result)

    def _render_into(self, depsgraph, scene, x0, y0, w, h, W, H, pixels):
        camera = scene.camera.evaluated_get(depsgraph) if scene.camera else None
        if camera is None:
            self.report({"ERROR"}, "pyre: the scene has no camera")
            return
        if camera.data.type != "PERSP":
            self.report({"ERROR"}, f"pyre: camera '{camera.name}' is {camera.data.type.lower()}: "
                                   "the pyre engine renders perspective cameras only")
            return
        volumes = _pyre_volume_objects(depsgraph)
        if not volumes:
            self.report({"WARNING"}, "pyre: no pyre volume in the scene (File > Import > pyre VDB)")
            return
        if len(volumes) > 1:
            self.report({"WARNING"}, f"pyre: {len(volumes)} pyre volumes; only '{volumes[0][0].name}' is rendered")
        obj, matrix_world = volumes[0]
        # The material's emission strength (2^EV / pyre:emission_scale, set by the importer
        # and editable), so that switching between Cycles and this engine keeps the
        # brightness.
        material = next(m for m in obj.data.materials if m and m.node_tree and "pyre emission" in m.node_tree.nodes)
        strength = float(material.node_tree.nodes["pyre emission"].inputs["Strength"].default_value)
        t_start = time.perf_counter()
        path = _file_of(obj.data)
        library = self.library()
        volume = self._volumes.get(path)
        if volume is None:
            self._volumes.clear()  # one frame's volume at a time
            volume = libpyre.Volume(library, path)
            self._volumes[path] = volume
        t_loaded = time.perf_counter()
        ne = volume.emission_channels
        if ne != 3:
            self.report({"ERROR"}, f"pyre: {path}: {ne} emission channels; the engine renders rgb emission")
            return
        origins, directions = camera_rays(scene, camera, world_to_file(obj.data, matrix_world), x0, y0, w, h, W, H)
        radiance = np.zeros((h * w, ne), dtype=np.float32)
        transmittance = np.ones(h * w, dtype=np.float32)
        t_rays = time.perf_counter()
        threads = scene.render.threads if scene.render.threads_mode == "FIXED" else 0
        per_batch = ROWS_PER_BATCH * w
        for a in range(0, h * w, per_batch):
            if self.test_break():
                return
            b = min(a + per_batch, h * w)
            volume.integrate(origins[a:b], directions[a:b], radiance[a:b], transmittance[a:b], threads)
            self.update_progress(b / (h * w))
        pixels[:, :3] = radiance * strength
        pixels[:, 3] = 1.0 - transmittance
        t_end = time.perf_counter()
        self.report({"INFO"}, f"pyre: {path}: load {t_loaded - t_start:.3f} s, rays {t_rays - t_loaded:.3f} s, "
                              f"march {t_end - t_rays:.3f} s ({w}x{h})")


class PyrePreferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    library_path: bpy.props.StringProperty(name="libpyre.so", subtype="FILE_PATH",
                                           description="pyre's C ABI library (empty: $PYRE_LIBRARY, or beside "
                                                       "the `pyre` executable on $PATH)")
    pyre_path: bpy.props.StringProperty(name="pyre", subtype="FILE_PATH",
                                        description="The `pyre` executable for baking Mantaflow caches (empty: "
                                                    "$PATH, or beside libpyre.so)")

    def draw(self, context):
        self.layout.prop(self, "library_path")
        self.layout.prop(self, "pyre_path")


class PYRE_PT_render(bpy.types.Panel):
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "render"
    bl_label = "pyre"
    COMPAT_ENGINES = {"PYRE"}

    @classmethod
    def poll(cls, context):
        return context.engine in cls.COMPAT_ENGINES

    def draw(self, context):
        col = self.layout.column()
        col.label(text="Renders the first pyre volume (File > Import > pyre VDB) with pyre's marcher.")
        col.label(text="Volumes only: no surfaces, lights or world. Perspective cameras.")
