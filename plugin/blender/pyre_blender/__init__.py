"""pyre for Blender: import pyre's fire VDBs as Volumes that Cycles renders as `pyre render` does.

Install: Edit > Preferences > Add-ons > Install... on a zip of this folder
(plugin/blender/pyre_blender), or copy the folder into Blender's scripts/addons.
Then File > Import > pyre VDB (.vdb), or from a script:
    bpy.ops.import_scene.pyre_vdb(filepath="fire.0024.vdb", exposure_ev=-8)
Blender 3.4 is the only version tested.
"""

bl_info = {
    "name": "pyre",
    "author": "pyre",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "File > Import > pyre VDB",
    "description": "Import pyre's physically based fire (emission, absorption) as Volumes for Cycles",
    "category": "Import-Export",
}

import bpy

from . import importer


def register():
    bpy.utils.register_class(importer.IMPORT_OT_pyre_vdb)
    bpy.types.TOPBAR_MT_file_import.append(importer.menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(importer.menu_import)
    bpy.utils.unregister_class(importer.IMPORT_OT_pyre_vdb)
