"""`popup-book solve` and the module's solve: two pictures in, a checked
design out; every bad option and bad picture refused with a message."""
import json

import numpy as np
import pytest

from conftest import ROOT, load, run_cli, write_png_rgba

PICTURES = ROOT / "blend_samples" / "pictures"
# Small, quick searches: the benchmark measures the real ones.
QUICK = ["--max-mechanisms", "2", "--max-extended", "2", "--seed", "3"]


@pytest.fixture(scope="module")
def solved(cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("solve") / "design.json"
    done = run_cli(cli, "solve", PICTURES / "disk.png", PICTURES / "triangle.png", "-o", out, *QUICK)
    return out, done


def test_solve_writes_a_checked_design(solved, cli):
    out, done = solved
    assert done.returncode == 0, done.stderr
    assert "collision-free" in done.stdout
    design = load(out)
    assert design["format"] == "popup-book/design"
    energy = design["energy"]
    assert energy["collision_free"] is True
    assert energy["E"] == pytest.approx(0.4 * (energy["Ec"] + energy["Ea"]) + 0.6 * energy["Ef"])
    assert 0 < energy["E"] < 1
    for name in ("source", "target"):
        bounds = design["patterns"][name]["bounds"]
        assert bounds[0] < bounds[2] and bounds[1] < bounds[3]
        assert bounds[2] - bounds[0] == pytest.approx(190)  # as large as the page's margins allow
    assert design["patterns"]["source"]["path"].endswith("disk.png")
    assert len(design["motion"]["t"]) >= 64
    types = [n["type"] for n in design["linkage_tree"]["nodes"]]
    assert sum(t != "EP" for t in types) <= 2 and types.count("EP") <= 2
    stats = design["solve"]
    assert stats["evaluations"] > 100 and stats["preset"] == "fast"
    assert stats["cancelled"] is False
    assert stats["device"] == "cpu"  # auto keeps the fast preset on the CPU
    assert run_cli(cli, "check", out).returncode == 0


def test_solve_refines_by_default_and_the_refined_design_checks(solved, cli, tmp_path):
    design = load(solved[0])
    refinement = design["refinement"]
    assert "refined" in solved[1].stdout
    cropped = refinement["cropped_patches"]
    # A patch's outline changes where it was cut or grew (into paper inside both pictures).
    assert cropped and sorted(o["patch"] for o in design["outlines"]) == sorted(set(cropped) | set(refinement["grown_patches"]))
    roles = {p["id"]: p["role"] for p in design["patches"]}
    # The ground is cut too (it is printed), a slide down to its spine
    # (refinement.h); the pull-tab never.
    assert all(roles[i] != "tab" for i in cropped)
    for kept in refinement["kept_whole"]:
        assert kept["patch"] not in cropped and f"patch {kept['patch']}" in kept["why"]
    for state in (0, 1):
        assert refinement["after"]["redundant_mm2"][state] <= refinement["before"]["redundant_mm2"][state]
        # Only slivers of what is seen, narrower than a knife cuts, are lost:
        # a small share of the picture.
        lost = refinement["after"]["unrepresented_mm2"][state] - refinement["before"]["unrepresented_mm2"][state]
        assert lost <= 0.01 * refinement["before"]["seen_mm2"][state]
    assert refinement["removed_mm2"] > 0
    # The energy is the search's, on the scale of the alternatives; the
    # refined patches' own is in the report.
    refined = refinement["energy"]
    assert refined["collision_free"] is True
    assert refined["E"] == pytest.approx(0.4 * (refined["Ec"] + refined["Ea"]) + 0.6 * refined["Ef"])

    whole = tmp_path / "whole.json"
    done = run_cli(cli, "solve", PICTURES / "disk.png", PICTURES / "triangle.png", "-o", whole, *QUICK, "--no-refine")
    assert done.returncode == 0, done.stderr
    unrefined = load(whole)
    assert "outlines" not in unrefined and "refinement" not in unrefined
    # Ranked by what is seen of them unrefined, the same search's designs.
    trees = [design["linkage_tree"]] + [a["linkage_tree"] for a in design["alternatives"]]
    assert unrefined["linkage_tree"] in trees


def test_alternatives_are_ranked_and_distinct(solved):
    design = load(solved[0])
    alternatives = design["alternatives"]
    assert 1 <= len(alternatives) <= 2
    # The fast preset ranks its refined designs by what is seen of them: the
    # flip term as a reader meets it (the share of the pictures showing the
    # other's print) with the refined IoU deficit, the worse state's twice.
    def seen(entry):
        e, iou = entry["energy"], entry["fidelity"]["iou"]
        return 0.4 * 4.0 * (2 / 3) * ((1 - iou[0]) + (1 - iou[1]) + (1 - min(iou))) + 0.6 * e["seen_flip"]
    ranks = [seen(design)] + [seen(a) for a in alternatives]
    assert ranks == sorted(ranks)
    for a in alternatives:  # each carries its own refined outlines
        assert all(set(o) == {"patch", "polygon"} for o in a.get("outlines", []))
    # solve names each, as the file ranks it.
    for k, a in enumerate(alternatives):
        iou = a["fidelity"]["iou"]
        assert ("ranked design %d: IoU %.3f / %.3f, collision-free, %s" % (k + 2, iou[0], iou[1], a["configuration"])
                in solved[1].stdout)
    # Each its own design (two growths may reach one configuration by different trees).
    trees = [json.dumps(t, sort_keys=True) for t in [design["linkage_tree"]] + [a["linkage_tree"] for a in alternatives]]
    assert len(set(trees)) == len(trees)


def test_fidelity_is_what_a_raster_of_the_flat_states_shows(solved):
    """The solver's exact-polygon fidelity against a raster made here from
    the pictures' alpha and the design's own polygons and poses."""
    from seen_from_above import seen_fidelity
    design = load(solved[0])
    raster = seen_fidelity(solved[0])
    for key in ("iou", "redundant_share", "unrepresented_share"):
        for state in (0, 1):
            assert design["fidelity"][key][state] == pytest.approx(raster[key][state], abs=0.015), (key, state)
    assert "IoU" in solved[1].stdout


def test_check_prints_the_fidelity_of_the_design_as_it_is(solved, cli, tmp_path):
    design = load(solved[0])
    del design["fidelity"]  # as an older design: computed when read
    older = tmp_path / "older.json"
    older.write_text(json.dumps(design))
    checked = run_cli(cli, "check", older)
    assert checked.returncode == 0, checked.stdout
    iou = load(solved[0])["fidelity"]["iou"]
    assert f"first state: IoU {iou[0]:.3f}" in checked.stdout
    assert f"second state: IoU {iou[1]:.3f}" in checked.stdout
    design["patterns"]["source"]["path"] = "/no/such/picture.png"
    older.write_text(json.dumps(design))
    checked = run_cli(cli, "check", older)
    assert checked.returncode == 0 and "fidelity: unknown" in checked.stdout


def picture_centre(bounds):
    return (bounds[0] + bounds[2]) / 2, (bounds[1] + bounds[3]) / 2


def test_the_target_picture_moves_no_further_than_asked_and_solve_says_where(solved, cli, tmp_path):
    """The growths each place the target picture at the page's centre or
    the shift away along an axis or a diagonal; every ranked design says
    where its picture went, and the source picture never moves."""
    design, shift = load(solved[0]), 6.0  # the default
    assert design["options"]["target_shift"] == shift
    assert picture_centre(design["patterns"]["source"]["bounds"]) == (0, 0)
    target = design["patterns"]["target"]["bounds"]
    centres = [picture_centre(target)] + [picture_centre(a.get("target_bounds", target))
                                          for a in design["alternatives"]]
    for x, y in centres:
        assert x in (-shift, 0, shift) and y in (-shift, 0, shift), (x, y)
    # The picture keeps its size wherever it lies.
    for a in design["alternatives"]:
        bounds = a.get("target_bounds", target)
        assert bounds[2] - bounds[0] == pytest.approx(target[2] - target[0])
        assert bounds[3] - bounds[1] == pytest.approx(target[3] - target[1])
    said = solved[1].stdout
    assert ("the target picture moved" in said) == (centres[0] != (0, 0)), said
    # An alternative's line where its picture lies elsewhere than the design's.
    assert said.count("its target picture") == sum(c != centres[0] for c in centres[1:])

    kept = tmp_path / "kept.json"
    done = run_cli(cli, "solve", PICTURES / "disk.png", PICTURES / "triangle.png", "-o", kept, *QUICK,
                   "--target-shift", "0")
    assert done.returncode == 0 and "moved" not in done.stdout
    kept_design = load(kept)
    assert picture_centre(kept_design["patterns"]["target"]["bounds"]) == (0, 0)
    assert not any("target_bounds" in a for a in kept_design["alternatives"])


def test_same_seed_same_design(solved, cli, tmp_path):
    again = tmp_path / "again.json"
    assert run_cli(cli, "solve", PICTURES / "disk.png", PICTURES / "triangle.png", "-o", again, *QUICK,
                   "--threads", "1").returncode == 0
    a, b = load(solved[0]), load(again)
    assert a["linkage_tree"] == b["linkage_tree"]
    assert a["energy"] == b["energy"]
    assert a["solve"]["evaluations"] == b["solve"]["evaluations"]


@pytest.mark.parametrize("args, message", [
    (["--preset", "slow"], "--preset takes fast or paper"),
    (["--max-mechanisms", "0"], "--max-mechanisms takes a whole number from 1 to 5"),
    (["--max-mechanisms", "6"], "from 1 to 5"),
    (["--max-extended", "13"], "--max-extended takes a whole number from 0 to 12"),
    (["--alternatives", "0"], "--alternatives"),
    (["--threads", "257"], "--threads takes a whole number from 0 to 256, not '257'"),
    (["--time-limit", "-1"], "--time-limit takes a number from 0 to 1000000 s"),
    (["--target-shift", "11"], "--target-shift takes a number from 0 to 10 mm"),
    (["--page-size", "210"], "--page-size takes WxH"),
    (["--page-size", "axb"], "--page-size takes a number from 50 to 1000 mm"),
    (["--seed", "-1"], "--seed"),
    (["--device", "gpu"], "--device takes auto, cpu or cuda"),
    (["--frobnicate"], "unknown option"),
])
def test_bad_options_are_refused(cli, tmp_path, args, message):
    out = tmp_path / "x.json"
    done = run_cli(cli, "solve", PICTURES / "disk.png", PICTURES / "triangle.png", "-o", out, *args)
    assert done.returncode == 2
    assert message in done.stderr
    assert not out.exists()


def test_one_picture_or_no_output_is_a_usage_error(cli, tmp_path):
    assert run_cli(cli, "solve", PICTURES / "disk.png", "-o", tmp_path / "x.json").returncode == 2
    done = run_cli(cli, "solve", PICTURES / "disk.png", PICTURES / "triangle.png")
    assert done.returncode == 2 and "-o" in done.stderr


def test_bad_pictures_are_refused_saying_which(cli, tmp_path):
    out = tmp_path / "x.json"
    missing = run_cli(cli, "solve", tmp_path / "nope.png", PICTURES / "triangle.png", "-o", out)
    assert missing.returncode == 1 and "nope.png" in missing.stderr and "no such file" in missing.stderr
    text = tmp_path / "text.png"
    text.write_text("not a picture")
    junk = run_cli(cli, "solve", PICTURES / "disk.png", text, "-o", out)
    assert junk.returncode == 1 and "text.png" in junk.stderr and "not a picture" in junk.stderr
    noise = tmp_path / "noise.png"
    rgba = np.random.default_rng(0).integers(0, 256, (64, 64, 4), dtype=np.uint8)
    rgba[..., 3] = 255
    write_png_rgba(noise, rgba)
    opaque = run_cli(cli, "solve", noise, PICTURES / "disk.png", "-o", out)
    assert opaque.returncode == 1 and "transparency" in opaque.stderr
    empty = tmp_path / "empty.png"
    write_png_rgba(empty, np.zeros((64, 64, 4), dtype=np.uint8))
    nothing = run_cli(cli, "solve", empty, PICTURES / "disk.png", "-o", out)
    assert nothing.returncode == 1 and "no shape" in nothing.stderr
    assert not out.exists()


def test_module_solve_reports_progress_and_cancels(native):
    seen = []

    def progress(fraction, best):
        seen.append((fraction, best))
        return len(seen) < 5

    design = json.loads(native.solve(str(PICTURES / "square.png"), str(PICTURES / "disk.png"), max_mechanisms=2,
                                     max_extended=1, threads=1, progress=progress))
    assert len(seen) == 5
    assert all(0.0 <= f <= 1.0 for f, _ in seen)
    assert design["solve"]["cancelled"] is True
    assert design["energy"]["E"] > 0
    with pytest.raises(native.PopupError, match="Max Mechanisms must be from 1 to 5, not 9"):
        native.solve(str(PICTURES / "square.png"), str(PICTURES / "disk.png"), max_mechanisms=9)
    with pytest.raises(native.PopupError, match="unknown preset"):
        native.solve(str(PICTURES / "square.png"), str(PICTURES / "disk.png"), preset="slow")
    with pytest.raises(native.PopupError, match="unknown device 'gpu'"):
        native.solve(str(PICTURES / "square.png"), str(PICTURES / "disk.png"), device="gpu")


def test_asking_for_the_gpu_without_one_says_why(cli, tmp_path):
    out = tmp_path / "x.json"
    done = run_cli(cli, "solve", PICTURES / "disk.png", PICTURES / "triangle.png", "-o", out, *QUICK,
                   "--device", "cuda")
    if done.returncode == 0:
        pytest.skip("this build evaluates on a GPU here: nothing is missing")
    assert done.returncode == 1
    assert "no GPU evaluation" in done.stderr and ("built without CUDA" in done.stderr or "CUDA device" in done.stderr)
    assert not out.exists()


def png_size(path):
    """Width and height from a PNG's IHDR chunk."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def test_paint_writes_both_faces_of_every_patch(solved, cli, tmp_path):
    out = tmp_path / "painted.json"
    done = run_cli(cli, "paint", solved[0], "-o", out, "--dpi", "50")
    assert done.returncode == 0, done.stderr
    design = load(out)
    pages = [t for t in design["textures"] if t["patch"] is None]
    textures = [t for t in design["textures"] if t["patch"] is not None]
    assert len(pages) == 1 and (out.parent / pages[0]["path"]).exists()
    assert pages[0]["size"][0] == pytest.approx(design["page"]["width"], abs=0.6)
    assert pages[0]["size"][1] == pytest.approx(design["page"]["height"], abs=0.6)
    assert len(textures) == 2 * len(design["patches"])
    assert {(t["patch"], t["face"]) for t in textures} == {(p["id"], f) for p in design["patches"]
                                                           for f in ("front", "back")}
    for t in textures:
        image = out.parent / t["path"]
        assert image.exists(), image
        width, height = png_size(image)
        # 50 dpi: a pixel is 0.508 mm, and the image spans the patch.
        assert t["size"][0] == pytest.approx(width * 25.4 / 50)
        assert t["size"][1] == pytest.approx(height * 25.4 / 50)
        polygon = next(p["polygon"] for p in design["patches"] if p["id"] == t["patch"])
        for x, y in polygon:
            assert t["origin"][0] - 1e-6 <= x <= t["origin"][0] + t["size"][0] + 1e-6
            assert t["origin"][1] - t["size"][1] - 1e-6 <= y <= t["origin"][1] + 1e-6
    assert run_cli(cli, "check", out).returncode == 0


def test_paint_refuses_what_it_cannot_paint(solved, cli, tmp_path):
    out = tmp_path / "x.json"
    for dpi in ("5", "5000", "abc"):
        done = run_cli(cli, "paint", solved[0], "-o", out, "--dpi", dpi)
        assert done.returncode == 2 and "--dpi" in done.stderr
    grey = run_cli(cli, "paint", solved[0], "-o", out, "--redundant-paint", "grey")
    assert grey.returncode == 2 and "--redundant-paint takes average or page" in grey.stderr
    bare = run_cli(cli, "paint", ROOT / "blend_samples" / "designs" / "pm_root.json", "-o", out)
    assert bare.returncode == 1 and "no pictures" in bare.stderr
    moved = load(solved[0])
    moved["patterns"]["target"]["path"] = str(tmp_path / "gone.png")
    (tmp_path / "moved.json").write_text(json.dumps(moved))
    gone = run_cli(cli, "paint", tmp_path / "moved.json", "-o", out)
    assert gone.returncode == 1 and "gone.png" in gone.stderr
    assert not out.exists()


def test_the_module_says_whether_a_gpu_can_be_used(native):
    why_not = native.gpu_unavailable_reason()
    if not why_not:
        pytest.skip("this build evaluates on a GPU here: nothing is missing")
    with pytest.raises(native.PopupError) as failure:
        native.solve(str(PICTURES / "disk.png"), str(PICTURES / "triangle.png"), max_mechanisms=1, max_extended=0,
                     device="cuda")
    assert why_not in str(failure.value)
