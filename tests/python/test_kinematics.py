"""Kinematic facts read from the motion in simulated design files (the
JSON contract), independently of the solver's own invariant checks."""
import numpy as np
import pytest

from conftest import EXAMPLE_IDS, load, poses, world_vertices


@pytest.fixture(scope="module")
def designs(cli_simulated):
    """Every example as written by `popup-book simulate`: {name: design dict}."""
    out = {}
    for name, (path, proc) in cli_simulated.items():
        assert proc.returncode == 0, proc.stderr
        out[name] = load(path)
    return out


def patch_id(design, role, index, node=None):
    """The id of the patch with this role, node and index (T1..T4)."""
    found = [p["id"] for p in design["patches"]
             if p["role"] == role and p["node"] == node and p["index"] == index]
    assert len(found) == 1, (role, node, index)
    return found[0]


def hinge(design, node, index):
    found = [h for h in design["hinges"] if h["node"] == node and h["index"] == index]
    assert len(found) == 1, (node, index)
    return found[0]


def rotation_angle(R):
    """Unsigned rotation angle of a 3x3 rotation, in [0, pi]."""
    return float(np.arccos(np.clip((np.trace(R) - 1) / 2, -1.0, 1.0)))


def homogeneous(point2):
    return np.array([point2[0], point2[1], 0.0, 1.0])


# --- facts for every example ----------------------------------------------------

@pytest.mark.parametrize("name", EXAMPLE_IDS)
def test_poses_are_rigid(designs, name):
    P = poses(designs[name])
    R = P[..., :3, :3]
    np.testing.assert_allclose(np.einsum("spji,spjk->spik", R, R), np.broadcast_to(np.eye(3), R.shape), atol=1e-9)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-9)  # no mirroring
    np.testing.assert_array_equal(P[..., 3, :], np.broadcast_to([0.0, 0.0, 0.0, 1.0], P[..., 3, :].shape))


@pytest.mark.parametrize("name", EXAMPLE_IDS)
def test_both_end_states_are_flat(designs, name):
    for v in world_vertices(designs[name]):
        assert np.abs(v[0, :, 2]).max() < 1e-9  # t = 0
        assert np.abs(v[-1, :, 2]).max() < 1e-6  # t = 1


@pytest.mark.parametrize("name", EXAMPLE_IDS)
def test_hinges_stay_shared(designs, name):
    # both endpoints of every hinge, carried by each of its two patches,
    # stay together at every sample
    d = designs[name]
    P = poses(d)
    for h in d["hinges"]:
        i, j = h["patches"]
        for end in h["line"]:
            e = homogeneous(end)
            gap = np.linalg.norm(P[:, i] @ e - P[:, j] @ e, axis=-1).max()
            assert gap < 1e-6, f"hinge {h['id']} opens by {gap} mm"


@pytest.mark.parametrize("name", EXAMPLE_IDS)
def test_every_hinge_turns_by_pi(designs, name):
    # relative rotation of the two patches: none at t = 0, pi at t = 1, so
    # one of them ends face down relative to the other
    d = designs[name]
    R = poses(d)[..., :3, :3]
    for h in d["hinges"]:
        i, j = h["patches"]
        assert rotation_angle(R[0, i].T @ R[0, j]) == pytest.approx(0.0, abs=1e-9)
        assert rotation_angle(R[-1, i].T @ R[-1, j]) == pytest.approx(np.pi, abs=1e-6), f"hinge {h['id']}"
        assert R[-1, i, 2, 2] * R[-1, j, 2, 2] == pytest.approx(-1.0, abs=1e-9)


@pytest.mark.parametrize("name", EXAMPLE_IDS)
def test_glued_patches_move_together(designs, name):
    # patches of one body (an EP or tab glued to its host) share one pose
    d = designs[name]
    P = poses(d)
    for p in d["patches"]:
        if p["glued_to"] is not None:
            host = d["patches"][p["glued_to"]]
            assert host["body"] == p["body"]
            np.testing.assert_allclose(P[:, p["id"]], P[:, host["id"]], atol=1e-12)


@pytest.mark.parametrize("name", EXAMPLE_IDS)
def test_ground_stays_put_and_steps_are_small(designs, name):
    d = designs[name]
    P = poses(d)
    ground = patch_id(d, "ground", 1, node=0)
    np.testing.assert_allclose(P[:, ground], np.broadcast_to(np.eye(4), P[:, ground].shape), atol=1e-12)
    # default --max-step: no vertex moves over 1 mm between neighbouring states
    step = max(np.linalg.norm(np.diff(v, axis=0), axis=-1).max() for v in world_vertices(d))
    assert step <= 1.0 + 1e-9


# --- the PM root (pm_root.json) -------------------------------------------------

@pytest.fixture(scope="module")
def pm(designs):
    return designs["pm_root"]


def test_pm_coupler_translates_by_2b(pm):
    b = pm["linkage_tree"]["nodes"][0]["parameters"][2]  # d2: distance h1 -> h2
    assert b == 30
    h1, h2 = (np.array(hinge(pm, 0, k)["line"], float) for k in (1, 2))
    along = (h1[1] - h1[0]) / np.linalg.norm(h1[1] - h1[0])
    across = np.array([-along[1], along[0]])
    if np.dot(h2[0] - h1[0], across) < 0:
        across = -across  # from h1 towards h2
    assert np.dot(h2[0] - h1[0], across) == pytest.approx(b)

    coupler = patch_id(pm, "mechanism", 3, node=0)
    end = poses(pm)[-1, coupler]
    np.testing.assert_allclose(end[:3, :3], np.eye(3), atol=1e-9)  # not rotated, face up
    shift = end[:3, 3]
    assert shift[2] == pytest.approx(0.0, abs=1e-9)
    assert np.dot(shift[:2], along) == pytest.approx(0.0, abs=1e-9)
    assert np.dot(shift[:2], across) == pytest.approx(-2 * b, abs=1e-9)  # back over h1
    np.testing.assert_allclose(shift, [0.0, -60.0, 0.0], atol=1e-9)  # here: hinges along x


def test_pm_rockers_end_flipped(pm):
    P = poses(pm)
    axis = np.array(hinge(pm, 0, 1)["line"], float)
    u = np.append((axis[1] - axis[0]) / np.linalg.norm(axis[1] - axis[0]), 0.0)
    for index in (2, 4):
        end = P[-1, patch_id(pm, "mechanism", index, node=0)]
        assert end.reshape(-1)[10] == pytest.approx(-1.0, abs=1e-9)  # z axis points down
        # a half turn about the hinge direction
        np.testing.assert_allclose(end[:3, :3], 2 * np.outer(u, u) - np.eye(3), atol=1e-9)


def test_pm_rockers_turn_together_monotonically(pm):
    R = poses(pm)[..., :3, :3]
    t2 = np.array([rotation_angle(r) for r in R[:, patch_id(pm, "mechanism", 2, node=0)]])
    t4 = np.array([rotation_angle(r) for r in R[:, patch_id(pm, "mechanism", 4, node=0)]])
    np.testing.assert_allclose(t2, t4, atol=1e-9)  # a parallelogram: equal rocker angles
    assert t2[0] == 0.0 and t2[-1] == pytest.approx(np.pi, abs=1e-9)
    assert np.all(np.diff(t2) > 0)  # the input angle grows with t


def test_pm_t2_rotates_about_h1(pm):
    # T2 is hinged on the ground at h1: its points on h1 never move
    P = poses(pm)[:, patch_id(pm, "mechanism", 2, node=0)]
    for end in hinge(pm, 0, 1)["line"]:
        e = homogeneous(end)
        np.testing.assert_allclose(P @ e, np.broadcast_to(e, (len(P), 4)), atol=1e-9)


# --- the VM root (vm_root.json): a spherical four-bar ---------------------------

def test_vm_follower_angle(designs):
    # angle(h1,h2) = 25 deg, angle(h1,h4) = 50 deg: at theta = 90 deg the
    # follower phi is about 78.2 deg (DESIGN.md), not theta
    vm = designs["vm_root"]
    R = poses(vm)[..., :3, :3]
    theta = np.array([rotation_angle(r) for r in R[:, patch_id(vm, "mechanism", 2, node=0)]])
    phi = np.array([rotation_angle(r) for r in R[:, patch_id(vm, "mechanism", 4, node=0)]])
    assert np.all(np.diff(theta) > 0)
    assert np.degrees(np.interp(np.pi / 2, theta, phi)) == pytest.approx(78.2, abs=0.05)
    assert phi[-1] == pytest.approx(np.pi, abs=1e-6)


def test_vm_coupler_rotates_about_p(designs):
    # at t = 1 the coupler is turned in the plane about P by -2 angle(h1,h2)
    vm = designs["vm_root"]
    h1, h2 = (np.array(hinge(vm, 0, k)["line"], float) for k in (1, 2))
    p = h1[0]
    np.testing.assert_allclose(h2[0], p, atol=1e-9)  # all hinge lines start at P
    a1, a2 = (np.arctan2(*(h[1] - h[0])[::-1]) for h in (h1, h2))
    alpha = a2 - a1
    assert np.degrees(alpha) == pytest.approx(25.0, abs=1e-9)
    end = poses(vm)[-1, patch_id(vm, "mechanism", 3, node=0)]
    c, s = np.cos(-2 * alpha), np.sin(-2 * alpha)
    np.testing.assert_allclose(end[:3, :3], [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-9)
    np.testing.assert_allclose(end @ homogeneous(p), homogeneous(p), atol=1e-9)  # P stays
