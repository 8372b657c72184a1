"""Bake Blender's own fire with pyre: a Mantaflow Gas domain's OpenVDB cache through
`pyre bake`, imported with the importer's material and placed on the domain.

Facts of a Blender 3.4.1 cache (`CACHE/data/fluid_data_####.vdb`): no file metadata;
grids density, flame, shadow, temperature (normalised, 0 to about 3: pyre bakes it with
`--temperature-scale 1000`, so 1 is 1000 K) and velocity; z-up, Blender's own frame; and
transforms without translation: voxel (0, 0, 0) is the domain's lower bounding-box
corner, known only to the .blend. The baked frames keep Blender's frame and voxel
convention, so the imported object is the domain's box (no axis change, no half-voxel
shift).
"""

import glob
import os
import re
import shutil
import subprocess

import bpy
from mathutils import Matrix, Vector

from . import importer

MANTAFLOW_TEMPERATURE_SCALE_K = 1000.0


class BakeError(Exception):
    """Why the bake cannot run or failed; the message names the domain, file or program."""


def find_pyre(preference=""):
    """The `pyre` executable: the add-on preference, $PATH, or beside libpyre.so."""
    candidates = [preference, shutil.which("pyre") or ""]
    lib = os.environ.get("PYRE_LIBRARY", "")
    if lib:
        here = os.path.dirname(os.path.abspath(lib))
        candidates += [os.path.join(here, "pyre"), os.path.join(here, "..", "standalone", "pyre"),
                       os.path.join(here, "..", "bin", "pyre")]
    for c in candidates:
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return os.path.abspath(c)
    return None


def domain_settings(obj):
    """The Fluid modifier's domain settings of obj, or a BakeError saying what is missing."""
    if obj is None:
        raise BakeError("no active object: select a Mantaflow Gas domain")
    for m in obj.modifiers:
        if m.type == "FLUID" and m.fluid_type == "DOMAIN":
            d = m.domain_settings
            if d.domain_type != "GAS":
                raise BakeError(f"'{obj.name}' is a liquid domain: pyre bakes fire (a Gas domain)")
            if d.cache_data_format != "OPENVDB":
                raise BakeError(f"'{obj.name}': the cache format is {d.cache_data_format}: set Cache > Format to "
                                "OpenVDB and bake the cache again")
            return d
    raise BakeError(f"'{obj.name}' has no Fluid modifier of type Domain")


def cache_frames(domain_obj, settings):
    """{frame: path} of the cached fluid_data_####.vdb files in the cache's frame range."""
    data = os.path.join(bpy.path.abspath(settings.cache_directory), "data")
    frames = {}
    for path in glob.glob(os.path.join(data, "fluid_data_*.vdb")):
        m = re.search(r"fluid_data_(\d+)\.vdb$", path)
        if m and settings.cache_frame_start <= int(m.group(1)) <= settings.cache_frame_end:
            frames[int(m.group(1))] = path
    if not frames:
        raise BakeError(f"'{domain_obj.name}': no cached frames in {data} (bake the domain's cache first)")
    return dict(sorted(frames.items()))


def bake_mantaflow(context, domain_obj, output_dir, pyre_path=None, exposure_ev=importer.DEFAULT_EXPOSURE_EV,
                   progress=None):
    """Bake every cached frame of domain_obj with `pyre bake` into output_dir/fire.####.vdb,
    import them as a sequence on the domain, and return the new object. Frames before
    the first with a temperature grid (before anything burns) are left out."""
    settings = domain_settings(domain_obj)
    frames = cache_frames(domain_obj, settings)
    pyre = pyre_path or find_pyre()
    if not pyre:
        raise BakeError("the `pyre` executable was not found: set the add-on's preference, or put it on $PATH")
    os.makedirs(output_dir, exist_ok=True)
    outputs, unlit = [], []
    for k, (frame, path) in enumerate(frames.items()):
        out = os.path.join(output_dir, f"fire.{frame:04d}.vdb")
        proc = subprocess.run([pyre, "--quiet", "bake", path, "-o", out, "--temperature-scale",
                               repr(MANTAFLOW_TEMPERATURE_SCALE_K)], capture_output=True, text=True)
        message = proc.stderr.strip() or proc.stdout.strip()
        if proc.returncode != 0:
            # Mantaflow writes no temperature grid before anything burns (a cache's first
            # frames): those frames have no fire to bake. Any other failure stops the bake.
            if proc.returncode == 3 and "no temperature grid" in message and not outputs:
                unlit.append((frame, message))
                continue
            raise BakeError(f"pyre bake of cached frame {frame} failed (exit {proc.returncode}): {message}")
        outputs.append(out)
        if progress:
            progress(k + 1, len(frames))
    if not outputs:
        raise BakeError(f"'{domain_obj.name}': no cached frame has a temperature grid, so nothing burns "
                        f"(pyre bake of cached frame {unlit[0][0]} failed: {unlit[0][1]}); "
                        "give the domain's flow source Fire or Fire + Smoke")
    obj = importer.import_pyre_vdb(context, outputs[0], sequence=len(outputs) > 1, exposure_ev=exposure_ev,
                                   name=f"{domain_obj.name} (pyre)", blender_frame=True)
    # Voxel (0, 0, 0) of the cache is the domain's lower bounding-box corner.
    corner = Vector(min(c[a] for c in domain_obj.bound_box) for a in range(3))
    obj.matrix_world = domain_obj.matrix_world @ Matrix.Translation(corner)
    return obj


class OBJECT_OT_pyre_bake_mantaflow(bpy.types.Operator):
    """Bake the active Mantaflow Gas domain's OpenVDB cache with pyre (black-body emission) and import it"""

    bl_idname = "object.pyre_bake_mantaflow"
    bl_label = "Bake Fire with pyre"
    bl_options = {"REGISTER", "UNDO"}

    output_dir: bpy.props.StringProperty(name="Output", subtype="DIR_PATH", default="//pyre_bake/",
                                         description="Folder for the baked fire.####.vdb frames")
    exposure_ev: bpy.props.FloatProperty(name="Exposure (EV)", default=importer.DEFAULT_EXPOSURE_EV)

    @classmethod
    def poll(cls, context):
        try:
            domain_settings(context.active_object)
            return True
        except BakeError:
            return False

    def execute(self, context):
        prefs = context.preferences.addons.get(__package__)
        pyre_path = getattr(prefs.preferences, "pyre_path", "") if prefs else ""
        wm = context.window_manager
        try:
            out = bpy.path.abspath(self.output_dir)
            wm.progress_begin(0, 1)
            bake_mantaflow(context, context.active_object, out, find_pyre(bpy.path.abspath(pyre_path)),
                           self.exposure_ev, lambda k, n: wm.progress_update(k / n))
        except (BakeError, importer.ImportError_) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        finally:
            wm.progress_end()
        return {"FINISHED"}


def menu_object(self, context):
    self.layout.operator(OBJECT_OT_pyre_bake_mantaflow.bl_idname)
