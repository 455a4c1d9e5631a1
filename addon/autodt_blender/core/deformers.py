"""Modifiers that move a result again: a transfer's shape keys are the first thing Blender applies to
a mesh, so an armature (or any deforming modifier) of the result object moves them once more (a
target with its own rig ended 0.275 m off while its action played). A point cache played by a Mesh
Cache modifier after them replaces what they did. Needs no bpy: the caller lists the modifiers."""

#: Blender's modifier types that move vertices (the ones that add or remove geometry change the vertex
#: count, which a transfer refuses anyway).
DEFORMING = {
    "ARMATURE", "CAST", "CLOTH", "CORRECTIVE_SMOOTH", "CURVE", "DISPLACE", "HOOK", "LAPLACIANDEFORM",
    "LAPLACIANSMOOTH", "LATTICE", "MESH_CACHE", "MESH_DEFORM", "MESH_SEQUENCE_CACHE", "SHRINKWRAP",
    "SIMPLE_DEFORM", "SMOOTH", "SOFT_BODY", "SURFACE_DEFORM", "WARP", "WAVE", "VOLUME_DISPLACE",
}
TITLES = {"ARMATURE": "armature", "MESH_CACHE": "mesh cache", "MESH_SEQUENCE_CACHE": "mesh sequence cache",
          "SIMPLE_DEFORM": "simple deform", "SOFT_BODY": "soft body", "SURFACE_DEFORM": "surface deform",
          "MESH_DEFORM": "mesh deform", "LAPLACIANDEFORM": "Laplacian deform", "LAPLACIANSMOOTH": "smooth",
          "CORRECTIVE_SMOOTH": "smooth"}


def moving_modifiers(modifiers, ours_prefix):
    """The names of the modifiers that would move a shape-key result again. `modifiers`: the object's
    stack as (name, type, shown) (shown: on in the viewport or the render); `ours_prefix`: the names
    of the add-on's own Mesh Cache modifiers, which play results and are left out. (A point cache
    result needs no such check: its modifier goes last, after them, and replaces what they did.)"""
    return [name for name, kind, shown in modifiers
            if shown and kind in DEFORMING and not (kind == "MESH_CACHE" and name.startswith(ours_prefix))]


def describe(modifiers, names):
    """"its armature 'Armature'" or "its modifiers 'Armature' and 'Lattice'" for the warning."""
    kinds = {name: kind for name, kind, _ in modifiers}
    if len(names) == 1:
        return f"its {TITLES.get(kinds[names[0]], kinds[names[0]].lower())} modifier '{names[0]}'"
    return "its modifiers " + ", ".join(f"'{n}'" for n in names[:-1]) + f" and '{names[-1]}'"
