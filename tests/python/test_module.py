"""The Python module _popup_native: designs as JSON text, checks, patterns."""
import json
import math
import re
from collections import Counter

import numpy as np
import pytest

from conftest import (COUPLER_CROSSING, EXAMPLE_IDS, EXAMPLES, FIGURE9, UNDER_PAGE, load, poses, shoelace,
                      write_png_rgba)

# Parameters of each node type in full; a hinged child stores 2 fewer (the
# shared line is stored once). EPs: 2 per vertex, as many as given.
FULL_PARAMETERS = {"PM": 12, "VM": 13, "SM": 5}
HINGE_LINKAGES = {"inner", "opposite", "supplemental"}


@pytest.fixture(scope="module")
def simulated(native):
    """Every example read and simulated by the module: {name: design dict}."""
    return {p.stem: json.loads(native.simulate(native.read_design(str(p)))) for p in EXAMPLES}


@pytest.fixture(scope="module")
def checked(native, simulated):
    """check() of every simulated example, once: {name: report dict}."""
    return {name: json.loads(native.check(json.dumps(d))) for name, d in simulated.items()}


# --- read, simulate, validate ---------------------------------------------------

@pytest.mark.parametrize("name", EXAMPLE_IDS)
def test_read_design_rebuilds_geometry(native, name):
    d = json.loads(native.read_design(str(EXAMPLES[EXAMPLE_IDS.index(name)])))
    assert (d["format"], d["version"], d["units"]) == ("popup-book/design", 1, "mm")
    assert d["patches"] and d["hinges"]
    assert all(shoelace(p["polygon"]) > 0 for p in d["patches"])


@pytest.mark.parametrize("name", EXAMPLE_IDS)
def test_simulate_matches_the_cli(simulated, cli_simulated, name):
    out, proc = cli_simulated[name]
    assert proc.returncode == 0, proc.stderr
    written = load(out)
    mine = simulated[name]
    for key in ("patches", "hinges", "slits", "linkage_tree"):
        assert mine[key] == written[key], key
    assert mine["motion"]["t"] == pytest.approx(written["motion"]["t"], abs=1e-12)
    np.testing.assert_allclose(poses(mine), poses(written), atol=1e-9)


@pytest.mark.parametrize("name", EXAMPLE_IDS)
def test_simulated_output_revalidates(native, simulated, name):
    text = json.dumps(simulated[name])
    again = json.loads(native.validate_design(text))
    for key in ("patches", "hinges", "slits", "linkage_tree"):
        assert again[key] == simulated[name][key], key
    # the motion survives the round trip
    assert again["motion"]["t"] == pytest.approx(simulated[name]["motion"]["t"], abs=1e-12)
    np.testing.assert_allclose(poses(again), poses(simulated[name]), atol=1e-12)


def test_simulate_samples_option(native):
    d = json.loads(native.simulate(native.read_design(str(EXAMPLES[0])), samples=150))
    assert len(d["motion"]["t"]) >= 150


@pytest.mark.parametrize("name", EXAMPLE_IDS)
def test_parameter_count(simulated, name):
    tree = simulated[name]["linkage_tree"]
    expected = 0
    for node in tree["nodes"]:
        n = len(node["parameters"])
        if node["type"] == "EP":
            assert n % 2 == 0 and 6 <= n <= 12  # 3 to 6 vertices
        else:
            full = FULL_PARAMETERS[node["type"]]
            assert n == (full - 2 if node["linkage"] in HINGE_LINKAGES else full), node
        expected += n
    assert tree["parameter_count"] == expected


def test_figure9(simulated):
    # the paper's Figure 9: 1 VM, 2 PMs, 1 SM, 5 EPs, 98 parameters
    tree = simulated["figure9"]["linkage_tree"]
    assert tree["parameter_count"] == 98
    assert Counter(n["type"] for n in tree["nodes"]) == {"VM": 1, "PM": 2, "SM": 1, "EP": 5}
    assert len(simulated["figure9"]["slits"]) == 1  # the SM's slit


# --- check --------------------------------------------------------------------

@pytest.mark.parametrize("name", EXAMPLE_IDS)
def test_check_examples(checked, name):
    report = checked[name]
    assert report["degrees_of_freedom"] == 1
    assert report["invariants"]["failures"] == []
    inv = report["invariants"]
    assert inv["max_rigidity_error"] <= 1e-9
    assert inv["max_hinge_gap_mm"] <= 1e-6
    assert inv["max_flatness_mm"] <= 1e-6
    assert inv["max_hinge_turn_error"] <= 1e-6
    assert report["collision_free"] is True and report["collisions"] == []
    assert report["collision_samples"] >= 64
    assert report["ok"] is True


def test_check_accepts_tree_only_designs(native):
    # a design without motion checks the same as its simulated form
    report = json.loads(native.check(native.read_design(str(FIGURE9))))
    assert report["ok"] is True and report["degrees_of_freedom"] == 1


def pairs(report):
    return {tuple(c["patches"]) for c in report["collisions"]}


def check_file(native, path, **kwargs):
    return json.loads(native.check(native.read_design(str(path)), **kwargs))


def test_check_coupler_crossing(native):
    for ground in (None, True, False):  # no pair involves the page
        report = check_file(native, COUPLER_CROSSING, ground_collision=ground)
        assert report["collision_free"] is False and report["ok"] is False
        assert report["degrees_of_freedom"] == 1 and report["invariants"]["failures"] == []
        assert pairs(report) == {(3, 6), (7, 11)}
        for c in report["collisions"]:
            assert 0 < c["first_t"] <= c["last_t"] < 1


def test_check_under_page(native):
    # the page (None) is hit by the child PM's T2, T3, T4 when it is an obstacle
    expected = {(5, None), (6, None), (7, None)}
    assert pairs(check_file(native, UNDER_PAGE, ground_collision=True)) == expected
    assert pairs(check_file(native, UNDER_PAGE)) == expected  # the design's option is on
    free = check_file(native, UNDER_PAGE, ground_collision=False)
    assert free["collision_free"] is True and free["collisions"] == [] and free["ok"] is True

    # the design's option off: None follows it
    design = json.loads(native.read_design(str(UNDER_PAGE)))
    design["options"]["ground_collision"] = False
    assert json.loads(native.check(json.dumps(design)))["collision_free"] is True
    assert pairs(json.loads(native.check(json.dumps(design), ground_collision=True))) == expected


# --- errors -------------------------------------------------------------------

def test_errors_raise_popup_error(native, tmp_path):
    assert issubclass(native.PopupError, Exception)
    good = native.read_design(str(EXAMPLES[0]))
    missing = tmp_path / "nothere.json"
    with pytest.raises(native.PopupError, match="cannot read design file.*nothere.json"):
        native.read_design(str(missing))
    bad = tmp_path / "bad.json"
    bad.write_text("[1, 2")
    with pytest.raises(native.PopupError, match="bad.json: not valid JSON"):
        native.read_design(str(bad))
    with pytest.raises(native.PopupError, match="not valid JSON"):
        native.validate_design("{nope")
    with pytest.raises(native.PopupError, match="not valid JSON"):
        native.check("")
    with pytest.raises(native.PopupError, match="missing \"linkage_tree\""):
        native.validate_design(json.dumps({"format": "popup-book/design", "version": 1, "units": "mm",
                                          "page": {"width": 210, "height": 210}}))
    with pytest.raises(native.PopupError, match="samples must be at least 64"):
        native.simulate(good, samples=63)
    for step in (0.0, -1.0, float("nan")):
        with pytest.raises(native.PopupError, match="max_step_mm must be positive"):
            native.simulate(good, max_step_mm=step)
        with pytest.raises(native.PopupError, match="max_step_mm must be positive"):
            native.check(good, max_step_mm=step)


def test_validate_refuses_stale_geometry(native, simulated):
    d = json.loads(json.dumps(simulated["pm_root"]))
    d["patches"][1]["polygon"][2][1] += 1.0
    with pytest.raises(native.PopupError, match=r"patches\[1\]\.polygon"):
        native.validate_design(json.dumps(d))


# --- patterns -----------------------------------------------------------------

def disk_rgba(size, centre, radius):
    """A red disk, opaque, on a transparent background."""
    yy, xx = np.mgrid[0:size, 0:size]
    inside = (xx + 0.5 - centre[0]) ** 2 + (yy + 0.5 - centre[1]) ** 2 <= radius ** 2
    img = np.zeros((size, size, 4), np.uint8)
    img[inside] = (220, 30, 30, 255)
    return img, int(inside.sum())


def test_load_pattern_disk(native, tmp_path):
    r = 60.0
    img, pixels = disk_rgba(200, (100, 100), r)
    path = tmp_path / "disk.png"
    write_png_rgba(path, img)
    p = native.load_pattern(str(path))
    assert p["path"] == str(path)
    assert (p["width"], p["height"]) == (200, 200)
    assert p["shape_source"] == "alpha"
    assert p["shape_pixels"] == pytest.approx(np.pi * r * r, rel=0.03)
    assert p["shape_pixels"] == pytest.approx(pixels, rel=0.01)
    assert p["holes_px"] == [] and p["dropped_components"] == 0
    # the outline hugs the disk; counter-clockwise on the page is clockwise
    # (negative area) in pixel coordinates, y down
    outline = np.array(p["outline_px"])
    assert shoelace(outline) == pytest.approx(-np.pi * r * r, rel=0.03)
    distance = np.linalg.norm(outline - 100.0, axis=1)
    assert np.all(np.abs(distance - r) < 2.0)


def test_load_pattern_keeps_separate_parts(native, tmp_path):
    img, _ = disk_rgba(200, (80, 100), 50)
    small, small_pixels = disk_rgba(200, (170, 30), 12)
    img[small[..., 3] > 0] = small[small[..., 3] > 0]
    img[190:192, 5:7] = (255, 0, 0, 255)  # a speck of 4 pixels
    path = tmp_path / "two.png"
    write_png_rgba(path, img)
    p = native.load_pattern(str(path))
    assert p["dropped_components"] == 1
    assert p["shape_pixels"] == pytest.approx(np.pi * (50 * 50 + 12 * 12), rel=0.03)
    (part,) = p["other_parts_px"]
    assert all(x > 150 and y < 50 for x, y in part["outline_px"])


def test_load_pattern_errors(native, tmp_path):
    missing = tmp_path / "nothere.png"
    with pytest.raises(native.PopupError, match=re.escape(str(missing))):
        native.load_pattern(str(missing))
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"this is not a picture")
    with pytest.raises(native.PopupError, match="junk.png"):
        native.load_pattern(str(junk))
    empty = tmp_path / "empty.png"
    write_png_rgba(empty, np.zeros((64, 64, 4), np.uint8))  # all transparent: no shape
    with pytest.raises(native.PopupError, match="empty.png"):
        native.load_pattern(str(empty))


# --- outlines: refined or hand-edited patches ----------------------------------

def with_outline(design, patch, polygon):
    """The design (tree only) with one patch's outline replaced."""
    edited = {k: v for k, v in design.items() if k not in ("patches", "hinges", "slits", "motion")}
    edited["outlines"] = [{"patch": patch, "polygon": polygon}]
    return json.dumps(edited)


def test_an_outline_moving_a_hinge_corner_off_its_line_is_a_broken_hinge(native, simulated):
    design = simulated["pm_root"]
    polygon = [list(v) for v in design["patches"][2]["polygon"]]
    polygon[0][1] += 3.0  # pm_root's hinges run along x
    with pytest.raises(native.PopupError, match=r"outlines: patch 2 \(T3 of node 0\): broken hinge"):
        native.validate_design(with_outline(design, 2, polygon))


def test_an_outline_moving_a_hinge_corner_along_its_line_shortens_the_hinge(native, simulated):
    design = simulated["pm_root"]
    polygon = [list(v) for v in design["patches"][2]["polygon"]]
    corner = list(polygon[0])
    polygon[0][0] += 3.0 if polygon[1][0] > polygon[0][0] else -3.0  # along x, into the edge to vertex 1

    def hinge_ending_at(d, point):
        ends = [h for h in d["hinges"] if 2 in h["patches"] and min(math.dist(e, point) for e in h["line"]) < 1e-9]
        assert len(ends) == 1
        return ends[0]

    before = hinge_ending_at(design, corner)
    after = hinge_ending_at(json.loads(native.simulate(with_outline(design, 2, polygon))), polygon[0])
    assert after["id"] == before["id"]
    assert math.dist(*after["line"]) == pytest.approx(math.dist(*before["line"]) - 3.0, abs=1e-9)


def test_an_outline_swept_under_the_page_is_a_collision(native, simulated):
    design = simulated["ep_on_pm"]
    ep = next(p for p in design["patches"] if p["role"] == "extended" and p["id"] == 5)
    a, b = ep["polygon"][0], ep["polygon"][1]
    ex, ey = b[0] - a[0], b[1] - a[1]
    length = (ex * ex + ey * ey) ** 0.5
    tip = [(a[0] + b[0]) / 2 + 40 * ey / length, (a[1] + b[1]) / 2 - 40 * ex / length]  # 40 mm out of the edge
    spiked = [a, [a[0] + 0.45 * ex, a[1] + 0.45 * ey], tip, [a[0] + 0.55 * ex, a[1] + 0.55 * ey]] + ep["polygon"][1:]
    untouched = json.loads(native.check(with_outline(design, 5, ep["polygon"])))
    edited = json.loads(native.check(with_outline(design, 5, spiked)))
    assert untouched["collision_free"]
    assert not edited["collision_free"]
    assert [5, None] in [c["patches"] for c in edited["collisions"]]
    assert json.loads(native.validate_design(with_outline(design, 5, spiked)))["patches"][5]["polygon"] == spiked


# --- poses_at and paint (what the add-on bakes and textures with) ---------------

def test_poses_at_matches_the_sampled_motion(native, simulated):
    design = simulated["figure9"]
    ts = design["motion"]["t"][::17] + [design["motion"]["t"][-1]]
    got = np.asarray(native.poses_at(json.dumps(design), ts))
    stored = poses(design)[list(range(0, len(design["motion"]["t"]), 17)) + [-1]]
    assert got.shape == (len(ts), len(design["patches"]), 4, 4)
    assert np.abs(got.reshape(stored.shape) - stored).max() < 1e-9
    # Between samples too: the ground never moves, and every pose stays rigid.
    between = np.asarray(native.poses_at(json.dumps(design), [0.123, 0.777])).reshape(2, -1, 4, 4)
    assert np.allclose(between[:, 0], np.eye(4))
    rotations = between[:, :, :3, :3]
    assert np.allclose(np.einsum("spij,spkj->spik", rotations, rotations), np.eye(3), atol=1e-9)


def test_poses_at_refuses_states_outside_the_motion(native, simulated):
    for t in (-0.1, 1.5, float("nan")):
        with pytest.raises(native.PopupError, match="t must lie in"):
            native.poses_at(json.dumps(simulated["pm_root"]), [0.5, t])
        with pytest.raises(native.PopupError, match="t must lie in"):
            native.Design(json.dumps(simulated["pm_root"])).poses_at([t])


def test_a_design_read_once_poses_as_the_text_does(native, simulated):
    text = json.dumps(simulated["sm_on_vm"])
    design = native.Design(text)
    assert design.patch_count == len(simulated["sm_on_vm"]["patches"])
    ts = [0.0, 0.31, 0.5, 1.0]
    assert np.array_equal(design.poses_at(ts), native.poses_at(text, ts))
    assert json.loads(design.to_json())["linkage_tree"] == simulated["sm_on_vm"]["linkage_tree"]
    # Read and checked when made: a broken design never becomes one.
    broken = simulated["sm_on_vm"] | {"page": {"width": 10, "height": 210}}
    with pytest.raises(native.PopupError, match="page"):
        native.Design(json.dumps(broken))


def test_paint_binding_writes_textures(native, tmp_path):
    source, target = tmp_path / "disk.png", tmp_path / "square.png"
    yy, xx = np.mgrid[0:128, 0:128]
    disk = np.zeros((128, 128, 4), np.uint8)
    disk[(xx - 64) ** 2 + (yy - 64) ** 2 < 50 ** 2] = (200, 40, 30, 255)
    square = np.zeros((128, 128, 4), np.uint8)
    square[20:108, 20:108] = (30, 160, 40, 255)
    write_png_rgba(source, disk)
    write_png_rgba(target, square)
    design_path = tmp_path / "design.json"
    design_path.write_text(native.solve(str(source), str(target), max_mechanisms=1, max_extended=0, seed=2))
    out = tmp_path / "painted.json"
    faces = native.paint(str(design_path), str(out), 40)
    painted = load(out)
    assert faces == 2 * len(painted["patches"])
    assert len(painted["textures"]) == faces + 1  # and the page
    assert all((tmp_path / t["path"]).exists() for t in painted["textures"])
    with pytest.raises(native.PopupError, match="dpi"):
        native.paint(str(design_path), str(out), 5)
    with pytest.raises(native.PopupError, match="no pictures"):
        native.paint(str(FIGURE9), str(tmp_path / "bare.json"), 40)
