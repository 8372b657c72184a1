"""The pyre render engine: Blender's camera, pyre's marcher (libpyre.so, C ABI version 2).

Renders the scene's first Volume object whose material is the importer's (it has the
"pyre emission" node) with pyre's emission-absorption marcher, exactly as `pyre render`
integrates the file, and writes linear scene-referred radiance with alpha = 1 -
transmittance into the render result, so that Blender's colour management and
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

import bpy
import numpy as np
from mathutils import Matrix, Vector

from . import libpyre

ROWS_PER_BATCH = 16  # rows integrated per call: progress and cancelling in between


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


def camera_rays(scene, camera, x0, y0, w, h, W, H):
    """World-space origins and directions (float64, (h*w, 3), rows bottom to top as in
    Blender's render result) through the centres of pixels [x0, x0+w) x [y0, y0+h) of a
    W x H frame."""
    tr, br, bl, tl = [Vector(c) for c in camera.data.view_frame(scene=scene)]
    xs = (np.arange(x0, x0 + w, dtype=np.float64) + 0.5) / W
    ys = (np.arange(y0, y0 + h, dtype=np.float64) + 0.5) / H
    u, v = np.meshgrid(xs, ys)  # (h, w): row y, column x
    bl_, dx, dy = np.array(bl), np.array(br - bl), np.array(tl - bl)
    local = bl_[None, None, :] + u[..., None] * dx[None, None, :] + v[..., None] * dy[None, None, :]
    m = camera.matrix_world
    rot = np.array(m.to_3x3(), dtype=np.float64)
    directions = local.reshape(-1, 3) @ rot.T
    origins = np.broadcast_to(np.array(m.translation, dtype=np.float64), directions.shape).copy()
    return origins, np.ascontiguousarray(directions)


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
        pixels[:, 3] = 0.0
        try:
            self._render_into(depsgraph, scene, x0, y0, w, h, W, H, pixels)
        except libpyre.LibpyreError as e:
            self.report({"ERROR"}, f"pyre: {e}")
        result.layers[0].passes["Combined"].rect = pixels.tolist()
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
        path = _file_of(obj.data)
        library = self.library()
        volume = self._volumes.get(path)
        if volume is None:
            self._volumes.clear()  # one frame's volume at a time
            volume = libpyre.Volume(library, path)
            self._volumes[path] = volume
        ne = volume.emission_channels
        if ne != 3:
            self.report({"ERROR"}, f"pyre: {path}: {ne} emission channels; the engine renders rgb emission")
            return
        to_file = np.array(world_to_file(obj.data, matrix_world), dtype=np.float64)
        origins, directions = camera_rays(scene, camera, x0, y0, w, h, W, H)
        origins = np.ascontiguousarray(origins @ to_file[:3, :3].T + to_file[:3, 3])
        directions = np.ascontiguousarray(directions @ to_file[:3, :3].T)
        radiance = np.zeros((h * w, ne), dtype=np.float32)
        transmittance = np.ones(h * w, dtype=np.float32)
        threads = scene.render.threads if scene.render.threads_mode == "FIXED" else 0
        for row in range(0, h, ROWS_PER_BATCH):
            if self.test_break():
                return
            a, b = row * w, min(row + ROWS_PER_BATCH, h) * w
            volume.integrate(origins[a:b], directions[a:b], radiance[a:b], transmittance[a:b], threads)
            self.update_progress(min(row + ROWS_PER_BATCH, h) / max(h, 1))
        pixels[:, :3] = radiance
        pixels[:, 3] = 1.0 - transmittance


class PyrePreferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    library_path: bpy.props.StringProperty(name="libpyre.so", subtype="FILE_PATH",
                                           description="pyre's C ABI library (empty: $PYRE_LIBRARY, or beside "
                                                       "the `pyre` executable on $PATH)")

    def draw(self, context):
        self.layout.prop(self, "library_path")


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
