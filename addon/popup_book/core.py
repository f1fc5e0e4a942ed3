"""The add-on's plain core: the design's data turned into what the scene
needs, with numpy and dicts only. It never imports bpy (BlenderGIS keeps such
code in `core/`), so plain pytest tests it (tests/python/test_addon_core.py)
and the Blender modules stay thin."""
import re
from collections import deque

import numpy as np


def hinge_frame(origin, direction):
    """Flat-layout frame (mm): origin on the hinge, X along it, Z the page normal."""
    x = np.array([direction[0], direction[1], 0.0])
    x /= np.linalg.norm(x)
    z = np.array([0.0, 0.0, 1.0])
    frame = np.eye(4)
    frame[:3, 0], frame[:3, 1], frame[:3, 2] = x, np.cross(z, x), z
    frame[:2, 3] = origin
    return frame


def spanning_tree(design):
    """Parents of the patches in a tree over hinges and glue, rooted at the
    ground body: {patch id: (parent id or None, hinge dict or None)}, the
    order to build them in (parents first) and the loop-closing hinges."""
    patches = {p["id"]: p for p in design["patches"]}
    edges = {pid: [] for pid in patches}
    for p in design["patches"]:
        if p.get("glued_to") is not None:
            edges[p["id"]].append((p["glued_to"], None))
            edges[p["glued_to"]].append((p["id"], None))
    for h in design["hinges"]:
        i, j = h["patches"]
        edges[i].append((j, h))
        edges[j].append((i, h))
    parent, order, used = {}, [], set()
    roots = [pid for pid, p in patches.items() if p["body"] == 0 and p.get("glued_to") is None]
    for start in roots + sorted(patches):  # any unreachable patch becomes a root of its own
        if start in parent:
            continue
        parent[start] = (None, None)
        queue = deque([start])
        while queue:
            current = queue.popleft()
            order.append(current)
            for other, hinge in edges[current]:
                if other not in parent:
                    parent[other] = (current, hinge)
                    if hinge is not None:
                        used.add(hinge["id"])
                    queue.append(other)
    closing = [h for h in design["hinges"] if h["id"] not in used]
    return parent, order, closing


def patch_frame(patch, hinge):
    """A patch's own frame: on the hinge to its tree parent, or (glued and
    root patches) on its first edge."""
    if hinge is not None:
        a, b = np.asarray(hinge["line"], dtype=float)
        return hinge_frame(a, b - a)
    polygon = np.asarray(patch["polygon"], dtype=float)
    return hinge_frame(polygon[0], polygon[1] - polygon[0])


def counter_clockwise(polygon):
    """The polygon's vertices (an array) wound counter-clockwise."""
    p = np.asarray(polygon, dtype=float)
    area = 0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
    return p if area > 0 else p[::-1]


def layer_ranks(design, poses):
    """Stacking order of the patches at one state (lowest first), from their
    vertex means' heights in `poses` (per patch, 4x4, mm); glued pieces above
    what they are glued to."""
    depth = {}
    by_id = {p["id"]: p for p in design["patches"]}

    def glue_depth(pid):
        if pid not in depth:
            g = by_id[pid].get("glued_to")
            depth[pid] = 0 if g is None else 1 + glue_depth(g)
        return depth[pid]

    keys = []
    for k, p in enumerate(design["patches"]):
        c = np.mean(np.asarray(p["polygon"], dtype=float), axis=0)
        height = (poses[k] @ np.array([c[0], c[1], 0.0, 1.0]))[2]
        keys.append((round(height, 4), glue_depth(p["id"]), p["id"]))
    order = sorted(range(len(keys)), key=lambda k: keys[k])
    return {design["patches"][k]["id"]: rank for rank, k in enumerate(order)}


def texture_entries(design):
    """{(patch id or None, 'front'|'back'): texture entry}."""
    return {(t["patch"], t["face"]): t for t in design.get("textures", [])}


def uv_of(points_mm, entry):
    """Texture coordinates of flat-layout points in a texture's rectangle."""
    (x0, y0), (w, h) = entry["origin"], entry["size"]
    return [((x - x0) / w, 1.0 - (y0 - y) / h) for x, y in points_mm]


def named_by_object(message, names):
    """A solver message with its patches ("patch 3 (T2 of node 0)") named by
    the objects the user sees ({patch id: object name})."""
    return re.sub(r"\bpatch (\d+)(?: \([^)]*\))?",
                  lambda m: "'%s'" % names[int(m.group(1))] if int(m.group(1)) in names else m.group(0), message)


def frames_of(by_frame, first_t, last_t):
    """The frames whose Pull lies in [first_t, last_t], as text."""
    frames = [f for f, t in by_frame if first_t - 1e-9 <= t <= last_t + 1e-9]
    if not frames:
        before = [f for f, t in by_frame if t < first_t]
        return "between frames %d and %d" % (before[-1], before[-1] + 1) if before and before[-1] < by_frame[-1][0] \
            else "beyond this Pull's range"
    return "at frame %d" % frames[0] if len(frames) == 1 else "from frame %d to %d" % (frames[0], frames[-1])


def collision_messages(names, report, by_frame):
    """The check report's collisions, by object name ({patch id: name}),
    frames and Pull ([(frame, t)])."""
    messages = []
    for c in report["collisions"]:
        i, j = c["patches"]
        other = "the page" if j is None else "'%s'" % names.get(j, j)
        pull = "Pull %.3f" % c["first_t"] if c["last_t"] - c["first_t"] < 5e-4 else \
            "Pull %.3f to %.3f" % (c["first_t"], c["last_t"])
        messages.append("'%s' collides with %s %s (%s)"
                        % (names.get(i, i), other, frames_of(by_frame, c["first_t"], c["last_t"]), pull))
    return messages


def range_warnings(by_frame):
    """What a Pull curve that stops short of either flat state leaves out."""
    warnings = []
    (first, t0), (last, t1) = by_frame[0], by_frame[-1]
    if t0 > 1e-3:
        warnings.append("Pull is already %.2f on the first frame (%d): the flat source never shows" % (t0, first))
    if t1 < 1.0 - 1e-3:
        warnings.append("Pull reaches only %.2f on the last frame (%d): the motion stops before the flat target"
                        % (t1, last))
    return warnings
