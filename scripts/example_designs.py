#!/usr/bin/env python3
"""Writes the hand-built example designs (blend_samples/designs/) and the
deliberately broken ones the tests use (tests/fixtures/designs/).

Each design is a linkage tree only; `popup-book simulate` derives the rest.
Extended patches are placed in the bilinear coordinates of their host patch
(u along its first hinge, v across to its second), so that they stay on the
host's side of both of its hinge lines whatever the host's shape.

usage: example_designs.py POPUP_BOOK_BINARY REPO_ROOT
"""
import json
import os
import subprocess
import sys
import tempfile

PM_ROOT = [90, -40, 30, 80, -50, 50, -50, 50, -50, 50, -50, 50]
VM_ROOT = [0, -60, 60, 25, 50, 0, 100, 0, 100, 0, 100, 0, 100]
# The hinges (1..4) bounding each patch T1..T4 of a four-bar.
PATCH_HINGES = {1: (1, 4), 2: (1, 2), 3: (2, 3), 4: (3, 4)}


def design(nodes, ground_collision=True):
    return {"format": "popup-book/design", "version": 1, "units": "mm",
            "page": {"width": 210, "height": 210},
            "options": {"ground_collision": ground_collision},
            "linkage_tree": {"nodes": nodes}}


def root(kind, params):
    return {"id": 0, "type": kind, "parent": None, "linkage": "root", "parameters": params}


def child(nodes, kind, parent, linkage, params, **links):
    node = {"id": len(nodes), "type": kind, "parent": parent, "linkage": linkage, "parameters": params}
    node.update(links)
    nodes.append(node)
    return node["id"]


class Builder:
    def __init__(self, binary):
        self.binary = binary

    def hinges(self, nodes):
        """The hinges the solver builds for these nodes, by (node, index)."""
        with tempfile.TemporaryDirectory() as tmp:
            src, out = os.path.join(tmp, "in.json"), os.path.join(tmp, "out.json")
            with open(src, "w") as f:
                json.dump(design(nodes), f)
            subprocess.run([self.binary, "simulate", src, "-o", out], check=True, stdout=subprocess.DEVNULL)
            with open(out) as f:
                built = json.load(f)
        return {(h["node"], h["index"]): h["line"] for h in built["hinges"]}

    def extended(self, nodes, parent, patch, uv):
        """An EP on patch T`patch` of node `parent` at bilinear points uv."""
        lines = self.hinges(nodes)
        (a0, a1), (b0, b1) = (lines[(parent, k)] for k in PATCH_HINGES[patch])

        def at(u, v):
            pa = [a0[i] + u * (a1[i] - a0[i]) for i in range(2)]
            pb = [b0[i] + u * (b1[i] - b0[i]) for i in range(2)]
            return [round((1 - v) * pa[i] + v * pb[i], 4) for i in range(2)]

        points = [at(u, v) for u, v in uv]
        area = sum(p[0] * q[1] - q[0] * p[1] for p, q in zip(points, points[1:] + points[:1]))
        if area < 0:
            points.reverse()
        return child(nodes, "EP", parent, "extended", [c for p in points for c in p], host_patch=patch)


# Bilinear outlines: a hexagon reaching past the host's end edge, and a quad.
HEXAGON = [(0.8, 0.15), (1.25, 0.1), (1.4, 0.5), (1.25, 0.9), (0.8, 0.85), (0.7, 0.5)]
HEXAGON_START = [(0.2, 0.15), (0.3, 0.5), (0.2, 0.85), (-0.25, 0.9), (-0.4, 0.5), (-0.25, 0.1)]
QUAD = [(0.85, 0.2), (1.3, 0.25), (1.3, 0.75), (0.85, 0.8)]


def examples(b):
    out = {}
    out["pm_root"] = [root("PM", PM_ROOT)]
    out["vm_root"] = [root("VM", VM_ROOT)]

    pm_child = [15, 35, -30, 30, -30, 30, -30, 30, -30, 30]
    for kind, hinge, host, params in [("inner", 1, 1, pm_child), ("supplemental", 3, 3, pm_child),
                                      ("opposite", 2, 2, [10, 25, -30, 30, -30, 30, -30, 30, -30, 30])]:
        nodes = [root("PM", PM_ROOT)]
        child(nodes, "PM", 0, kind, params, parent_hinge=hinge, host_patch=host)
        out["pm_on_pm_" + kind] = nodes

    vm_children = {"inner": (1, 1, [-50, 15, 25, 10, 90, 10, 80, 10, 50, 10, 70]),
                   "supplemental": (3, 3, [-50, 20, 30, 10, 90, 10, 60, 10, 60, 10, 60]),
                   "opposite": (2, 2, [-50, 10, 20, 10, 90, 10, 60, 10, 60, 10, 60])}
    for kind, (hinge, host, params) in vm_children.items():
        nodes = [root("PM", PM_ROOT)]
        child(nodes, "VM", 0, kind, params, parent_hinge=hinge, host_patch=host, reverse=False)
        out["vm_on_pm_" + kind] = nodes

    pm_on_vm = {"inner": (1, 1, [8, 20, 40, 90, 40, 90, 40, 90, 40, 90]),
                "supplemental": (3, 3, [8, 20, 40, 90, 40, 90, 40, 90, 40, 90]),
                "opposite": (2, 2, [6, 14, -90, -40, -90, -40, -90, -40, -90, -40])}
    for kind, (hinge, host, params) in pm_on_vm.items():
        nodes = [root("VM", VM_ROOT)]
        child(nodes, "PM", 0, kind, params, parent_hinge=hinge, host_patch=host)
        out["pm_on_vm_" + kind] = nodes

    nodes = [root("PM", PM_ROOT)]
    child(nodes, "SM", 0, "slide", [40, 60, -20, 20, 50], host_patch=1, slit_patch=3)
    out["sm_on_pm"] = nodes
    nodes = [root("VM", VM_ROOT)]
    child(nodes, "SM", 0, "slide", [20, 45, 30, 70, 70], host_patch=1, slit_patch=3)
    out["sm_on_vm"] = nodes

    for name, kind, params in [("ep_on_pm", "PM", PM_ROOT), ("ep_on_vm", "VM", VM_ROOT)]:
        nodes = [root(kind, params)]
        for patch in (1, 2, 3, 4):
            b.extended(nodes, 0, patch, QUAD)
        out[name] = nodes

    # Five basic mechanisms: a PM root, PMs inside and beside it, a V-fold
    # opposite, and a slide.
    nodes = [root("PM", PM_ROOT)]
    child(nodes, "PM", 0, "inner", pm_child, parent_hinge=1, host_patch=1)
    child(nodes, "PM", 0, "supplemental", pm_child, parent_hinge=3, host_patch=3)
    child(nodes, "VM", 0, "opposite", vm_children["opposite"][2], parent_hinge=2, host_patch=2, reverse=False)
    child(nodes, "SM", 0, "slide", [40, 60, -20, 20, 50], host_patch=1, slit_patch=3)
    b.extended(nodes, 0, 1, QUAD)
    b.extended(nodes, 2, 3, QUAD)
    out["five_mechanisms"] = nodes

    # The paper's Figure 9: a V-fold root linked to two PMs and two EPs; one
    # PM carries two EPs, the other an EP and a slide: 98 parameters.
    nodes = [root("VM", VM_ROOT)]
    pm_a = child(nodes, "PM", 0, "inner", pm_on_vm["inner"][2], parent_hinge=1, host_patch=1)
    pm_b = child(nodes, "PM", 0, "supplemental", [12, 30, 40, 90, 40, 90, 40, 90, 40, 90], parent_hinge=3, host_patch=3)
    b.extended(nodes, 0, 1, HEXAGON)
    b.extended(nodes, 0, 3, HEXAGON)
    b.extended(nodes, pm_a, 1, HEXAGON)
    b.extended(nodes, pm_a, 3, HEXAGON)
    b.extended(nodes, pm_b, 1, HEXAGON_START)
    child(nodes, "SM", pm_b, "slide", [5, 20, 50, 80, 22], host_patch=1, slit_patch=3)
    out["figure9"] = nodes
    return out


def broken(b):
    out = {}
    # A child inside the root's first fold whose coupler reaches past the
    # root's far rocker: it crosses it on the way up.
    nodes = [root("PM", PM_ROOT)]
    child(nodes, "PM", 0, "inner", [15, 75, -30, 30, -30, 30, -30, 30, -30, 30], parent_hinge=1, host_patch=1)
    out["coupler_crossing"] = nodes
    # A V-fold inside the root's first fold whose coupler reaches under the
    # root's coupler: the two couplers cross only in the middle of the motion.
    nodes = [root("PM", PM_ROOT)]
    child(nodes, "VM", 0, "inner", [-50, 15, 25, 10, 90, 10, 120, 10, 120, 10, 70], parent_hinge=1, host_patch=1,
          reverse=False)
    out["couplers_crossing"] = nodes
    # A supplemental child beyond the ground's first hinge: the extension of
    # T2 it rides on swings below the page.
    nodes = [root("PM", PM_ROOT)]
    child(nodes, "PM", 0, "supplemental", [15, 35, -30, 30, -30, 30, -30, 30, -30, 30], parent_hinge=1, host_patch=1)
    out["under_page"] = nodes
    return out


def main():
    binary, repo = sys.argv[1], sys.argv[2]
    b = Builder(binary)
    for folder, made in [("blend_samples/designs", examples(b)), ("tests/fixtures/designs", broken(b))]:
        os.makedirs(os.path.join(repo, folder), exist_ok=True)
        for name, nodes in made.items():
            with open(os.path.join(repo, folder, name + ".json"), "w") as f:
                json.dump(design(nodes), f, indent=1)
                f.write("\n")
            print("wrote", os.path.join(folder, name + ".json"))


if __name__ == "__main__":
    main()
