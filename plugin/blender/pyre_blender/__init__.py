"""pyre for Blender: import pyre's fire VDBs as Volumes that Cycles renders as `pyre render` does.

Install: Edit > Preferences > Add-ons > Install... on a zip of this folder
(plugin/blender/pyre_blender), or copy the folder into Blender's scripts/addons.
Then File > Import > pyre VDB (.vdb), or from a script:
    bpy.ops.import_scene.pyre_vdb(filepath="fire.0024.vdb", exposure_ev=-8)
and render with Cycles, or with the "pyre" render engine (pyre's own marcher through
libpyre.so: set its path in the add-on's preferences or $PYRE_LIBRARY).
Blender 3.4 is the only version tested.
"""

bl_info = {
    "name": "pyre",
    "author": "pyre",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "File > Import > pyre VDB",
    "description": "Import pyre's physically based fire as Volumes for Cycles, and render them with pyre's marcher",
    "category": "Import-Export",
}

import bpy

from . import engine, importer, mantaflow

_classes = (importer.IMPORT_OT_pyre_vdb, mantaflow.OBJECT_OT_pyre_bake_mantaflow, engine.PyrePreferences,
            engine.PyreRenderEngine, engine.PYRE_PT_render)


def register():
    for c in _classes:
        bpy.utils.register_class(c)
    bpy.types.TOPBAR_MT_file_import.append(importer.menu_import)
    bpy.types.VIEW3D_MT_object.append(mantaflow.menu_object)


def unregister():
    bpy.types.VIEW3D_MT_object.remove(mantaflow.menu_object)
    bpy.types.TOPBAR_MT_file_import.remove(importer.menu_import)
    for c in reversed(_classes):
        bpy.utils.unregister_class(c)
