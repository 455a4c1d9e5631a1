"""AutoDT for Blender: automatic unpaired deformation transfer (Gao et al. 2018, VC-GAN).

Train a model from a source character's example shapes and a target character's example shapes (no
correspondence, no paired poses), then transfer a source animation onto the target as keyframed shape
keys. Training runs in a separate process; the panel is in the 3D viewport's sidebar (N), tab AutoDT.

The bpy modules are imported in register() so that the rest of the package (core/, native.py,
worker.py) can run in a plain Python without Blender.
"""

bl_info = {
    "name": "AutoDT",
    "author": "autodt",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > AutoDT",
    "description": "Automatic unpaired deformation transfer between two characters (VC-GAN)",
    "category": "Animation",
}

_modules = []


def register():
    from . import operators, preferences, properties, ui
    _modules[:] = [preferences, properties, operators, ui]
    for module in _modules:
        module.register()


def unregister():
    for module in reversed(_modules):
        module.unregister()
    _modules.clear()
