"""The check before training that a set holds enough different poses: an animated set whose frames
repeat one pose (an action shorter than the frame range, a rig that does not move) trains on copies
of one shape, and its result is the target's rest shape. Needs no bpy: the caller gives the frames an
object's animation covers, when it knows them."""

#: Two shapes are one pose when no sampled vertex moved more than this share of the set's size (the
#: rest shape's bounding-box diagonal): far below any pose a person would call another.
SAME_POSE = 1e-4
#: Vertices compared per shape, evenly spread over the mesh (all of them for a smaller mesh): the
#: check stays fast on a large set, and a moved limb moves many of them.
SAMPLED_VERTICES = 2000
#: Distinct poses training needs: 2 to learn anything; 5 when the preset holds pairs out to choose the
#: transfer method by error (2 held out, 3 left to fit on; see choice.validation).
MIN_POSES, MIN_POSES_WITH_CHOICE = 2, 5


def needed_poses(options):
    """How many distinct poses of each set the resolved training options need."""
    return MIN_POSES_WITH_CHOICE if float(options.get("choice.validation", 0)) > 0 else MIN_POSES


def distinct_poses(data, enough=None):
    """Indices of the shapes of `data` (a ShapeData) that differ from every earlier distinct one; the
    search stops once `enough` are found (250 frames of a moving robot: well under a second to find
    5, where comparing every frame with every other took 29 s)."""
    if not data.shapes:
        return []
    stride = 3 * max(1, data.vertex_count // SAMPLED_VERTICES)
    rest = data.shapes[0]
    size = sum((max(rest[axis::3]) - min(rest[axis::3])) ** 2 for axis in range(3)) ** 0.5
    tolerance = SAME_POSE * (size or 1.0)
    kept, kept_samples = [], []
    for index, shape in enumerate(data.shapes):
        values = [shape[axis::stride] for axis in range(3)]
        if all(_differ(values, other, tolerance) for other in kept_samples):
            kept.append(index)
            kept_samples.append(values)
            if enough is not None and len(kept) >= enough:
                break
    return kept


def _differ(a, b, tolerance):
    """True when some sampled coordinate of a and b differs by more than tolerance (stops at the first)."""
    return any(abs(x - y) > tolerance for axis in range(3) for x, y in zip(a[axis], b[axis]))


def pose_warning(data, needed, role, object_name=None, animated_frames=None):
    """One line when `data` (a ShapeData) holds fewer than `needed` distinct poses, else None. For an
    animated set (data.frames) it names the object and the frame range to use: the frames its
    animation covers (`animated_frames`, (first, last), when known), else those where its pose changes."""
    distinct = distinct_poses(data, enough=needed)
    if len(distinct) >= needed:
        return None
    poses = f"{len(distinct)} different pose{'s' if len(distinct) != 1 else ''}"
    need = f"training needs at least {needed}"
    if not data.frames:
        return f"{data.label} holds only {poses} among its {len(data)} shapes ({need}); add poses that differ"
    what = f"'{object_name}'" if object_name else data.label
    found = f"{role}: {what} shows only {poses} in frames {data.frames[0]}-{data.frames[-1]} ({need})"
    if animated_frames is not None:
        first, last = animated_frames
        return (f"{found}: its animation covers frames {first}-{last} only; use those frames, or an animation "
                f"with more movement")
    return (f"{found}: it moves only in frames {data.frames[distinct[0]]}-{data.frames[distinct[-1]]}; use a frame "
            f"range where it moves")
