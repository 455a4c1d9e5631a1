"""The add-on's core: everything that needs neither bpy nor the native module (shape data and its
checks, job folders, the training worker's protocol, model caching). Runs and is tested under any
Python 3.8+, inside Blender or not."""
