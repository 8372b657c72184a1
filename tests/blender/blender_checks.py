"""What tests/blender's Blender scripts share: the add-on installed from its zip into
the user folders the caller chose, and CHECK lines the C++ test reads
(tests/blender/test_blender_cycles.cpp, expect_checks_passed)."""
import bpy

failures = 0


def check(name, ok, detail=""):
    """Prints "CHECK name ok" or "CHECK name FAIL detail"."""
    global failures
    failures += 0 if ok else 1
    print(f"CHECK {name} {'ok' if ok else 'FAIL ' + str(detail)}")


def done():
    print("CHECKS DONE failures=%d" % failures)


def fresh_blender_with_addon(addon_zip):
    """Factory settings and an empty scene, then the pyre add-on from addon_zip, enabled."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.preferences.addon_install(filepath=addon_zip, overwrite=True)
    bpy.ops.preferences.addon_enable(module="pyre_blender")
    return bpy.context.scene
