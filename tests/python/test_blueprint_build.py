"""The blueprint of a design solved here and now, with the defaults, read back
from what is printed (the SVG's paths and texts, the PDF's text), not from
the layout: no glue over a slit, no text under 2 mm, tabs that name the piece
they go onto, steps numbered in the order they are done; and a design that
swings below its page is built free-standing."""
import json
import math
import re
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from conftest import BROKEN, ROOT, UNDER_PAGE, run_cli

SVG = "{http://www.w3.org/2000/svg}"
INKSCAPE = "{http://www.inkscape.org/namespaces/inkscape}"
PICTURES = ROOT / "blend_samples" / "pictures"
GLUE = "#d1d1d1"  # the fill of a glue area (the writer's kGlue)
FOOTER_TOP = 297 - 10 - 12  # A4 less the margin and the footer: below it, the legend


@pytest.fixture(scope="module")
def laid_out(cli, tmp_path_factory):
    """balloon -> rocket (a slide through a slit, pieces glued under the ground), solved and laid out on A4."""
    out = tmp_path_factory.mktemp("built")
    design = out / "balloon-rocket.json"
    solved = subprocess.run([cli, "solve", str(PICTURES / "balloon.png"), str(PICTURES / "rocket.png"), "-o", str(design),
                             "--seed", "1"], capture_output=True, text=True, timeout=600)
    assert solved.returncode == 0, solved.stderr
    nodes = json.loads(design.read_text())["linkage_tree"]["nodes"]
    assert any(n["type"] == "SM" for n in nodes), "these tests need a slide: pick a seed whose design has one"
    pdf, svg = out / "blueprint.pdf", out / "blueprint.svg"
    done = run_cli(cli, "blueprint", design, "-o", pdf, "--svg", svg)
    assert done.returncode == 0, done.stderr
    return design, pdf, svg, done


def points(d):
    return np.array([[float(x), float(y)] for x, y in re.findall(r"(-?[\d.]+) (-?[\d.]+)", d)])


def inside(polygon, p):
    """Even-odd test of a point against a polygon (rows of x, y)."""
    x, y = p
    hit = False
    for (x0, y0), (x1, y1) in zip(polygon, np.roll(polygon, -1, axis=0)):
        if (y0 > y) != (y1 > y) and x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
            hit = not hit
    return hit


def sheets(svg):
    """Per sheet: its glue areas (closed grey polygons of the print layer) and its slits (open straight cuts)."""
    root = ET.parse(svg).getroot()
    layers = {g.get("id"): g for g in root.findall(f"{SVG}g") if g.get(f"{INKSCAPE}groupmode") == "layer"}
    out = []
    for glue_group, cut_group in zip(layers["print"].findall(f"{SVG}g"), layers["cut"].findall(f"{SVG}g")):
        glue = [points(p.get("d")) for p in glue_group.iter(f"{SVG}path") if p.get("fill") == GLUE]
        glue = [g for g in glue if g[:, 1].max() < FOOTER_TOP]
        slits = [points(p.get("d")) for p in cut_group.iter(f"{SVG}path") if not p.get("d").endswith("Z")]
        slits = [s for s in slits if len(s) == 2 and s[:, 1].max() < FOOTER_TOP]
        out.append((glue, slits))
    return out, root


def test_no_glue_area_lies_over_a_slit(laid_out):
    _, _, svg, _ = laid_out
    found, _ = sheets(svg)
    slits = sum(len(s) for _, s in found)
    assert slits >= 1  # the slide's slit
    for number, (glue, cuts) in enumerate(found, 1):
        for a, b in cuts:
            # Every 0.2 mm of the slit, short of its last 0.05 mm: glue on both of its lips would close it. (A tab
            # through a slit is glued on the far face right beyond it: its glue borders the slit on one side.)
            length = np.linalg.norm(b - a)
            across = np.array([a[1] - b[1], b[0] - a[0]]) / length * 0.1
            for t in np.linspace(0.05 / length, 1 - 0.05 / length, max(3, int(length / 0.2))):
                p = a + t * (b - a)
                assert not any(inside(area, p + across) and inside(area, p - across) for area in glue), \
                    f"sheet {number}: a glue area covers the slit at {p}"


def test_printed_text_is_at_least_2_mm_and_tabs_name_their_target(laid_out):
    _, _, svg, _ = laid_out
    _, root = sheets(svg)
    texts = list(root.iter(f"{SVG}text"))
    assert texts
    assert min(float(t.get("font-size")) for t in texts) >= 2.0
    labels = [t.text for t in texts]
    onto = [s for s in labels if re.fullmatch(r"(A\d+ )?onto \d+", s or "")]
    assert onto, "no tab names the piece it is glued onto"
    # Every tab's label is also printed on a glue area: the tab finds its mark.
    tabs = set(re.findall(r"A\d+", " ".join(labels)))
    assert all(labels.count(t) + sum(1 for s in labels if s and s.startswith(t + " ")) >= 2 for t in tabs)


def test_steps_are_numbered_in_the_order_they_are_done(laid_out):
    _, pdf, _, _ = laid_out
    text = subprocess.run(["pdftotext", "-layout", str(pdf), "-"], capture_output=True, text=True).stdout
    numbers = [int(n) for n in re.findall(r"^\s*(\d+)\. ", text, flags=re.M)]
    assert numbers == list(range(1, len(numbers) + 1))
    assert "before gluing piece 1" not in text and "do this before" not in text
    # The ground goes onto the book page in one step, after what is glued under it.
    page_steps = [n for n, line in re.findall(r"^\s*(\d+)\. (.*)$", text, flags=re.M) if "onto the book page (" in line]
    assert len(page_steps) == 1
    for n, line in re.findall(r"^\s*(\d+)\. (.*)$", text, flags=re.M):
        if "is not on the book page yet" in line:
            assert int(n) < int(page_steps[0])


def test_the_command_reports_sheets_and_fill(laid_out, native):
    design, pdf, _, done = laid_out
    said = re.search(r"on (\d+) a4 sheets.*, (\d+)% of the sheets' printable area is paper", done.stdout)
    assert said, done.stdout
    result = native.blueprint(str(design), str(pdf))
    assert result["sheets"] == int(said.group(1))
    assert round(100 * result["fill"]) == int(said.group(2))
    assert result["free_standing"] is False
    assert [s.split(".")[0] for s in result["steps"]] == [str(n) for n in range(1, len(result["steps"]) + 1)]


def test_a_design_below_its_page_is_built_free_standing(cli, native, tmp_path):
    done = run_cli(cli, "blueprint", UNDER_PAGE, "-o", tmp_path / "b.pdf")
    assert done.returncode == 0, done.stderr
    assert "the pop-up stands free" in done.stdout
    result = native.blueprint(str(UNDER_PAGE), str(tmp_path / "m.pdf"))
    assert result["free_standing"] is True
    assert "This pop-up stands free" in result["steps"][0]
    assert not any("onto the book page (" in s for s in result["steps"])


SOLVED = sorted(BROKEN.glob("solved_*.json"))


def paper_of_sheets(svg, step=0.1):
    """Per sheet, the paper inside its closed cut outlines (mm^2), by scan
    lines `step` mm apart and the even-odd rule over every outline of the
    sheet: a hole cut out of a piece (even one whose outline touches the
    piece's, drawn as one loop) is no paper."""
    root = ET.parse(svg).getroot()
    layers = {g.get("id"): g for g in root.findall(f"{SVG}g") if g.get(f"{INKSCAPE}groupmode") == "layer"}
    out = []
    for sheet in layers["cut"].findall(f"{SVG}g"):
        loops = [points(p.get("d")) for p in sheet.iter(f"{SVG}path") if p.get("d").endswith("Z")]
        loops = [loop for loop in loops if loop[:, 1].max() < FOOTER_TOP]  # the legend's boxes below
        a = np.concatenate(loops)
        b = np.concatenate([np.roll(loop, -1, axis=0) for loop in loops])
        paper = 0.0
        for y in np.arange(a[:, 1].min() + 0.5 * step, a[:, 1].max(), step):
            crossing = (a[:, 1] > y) != (b[:, 1] > y)
            x = a[crossing, 0] + (y - a[crossing, 1]) * (b[crossing, 0] - a[crossing, 0]) / (b[crossing, 1] - a[crossing, 1])
            x.sort()
            paper += step * float(np.sum(x[1::2] - x[0::2]))
        out.append(paper)
    return out


@pytest.mark.parametrize("design", SOLVED, ids=lambda p: p.stem)
def test_solved_designs_pack_onto_few_sheets(cli, tmp_path, design):
    """Measured on the SVG: the paper over the sheets' printable area is what
    the command reports, and the pieces take at most two sheets more than
    their paper would at 90% fill (one piece alone on a sheet, or a packing
    that leaves half of each sheet empty, breaks it)."""
    svg = tmp_path / "b.svg"
    done = run_cli(cli, "blueprint", design, "-o", tmp_path / "b.pdf", "--svg", svg)
    assert done.returncode == 0, done.stderr
    said = re.search(r"on (\d+) a4 sheets.*, (\d+)% of the sheets' printable area is paper", done.stdout)
    paper = paper_of_sheets(svg)
    printable = (210 - 2 * 10) * (297 - 2 * 10 - 12)  # A4 inside the margins, above the footer
    assert len(paper) == int(said.group(1))
    fill = sum(paper) / (len(paper) * printable)
    assert abs(100 * fill - int(said.group(2))) <= 1.0
    assert len(paper) <= math.ceil(sum(paper) / (0.9 * printable)) + 2, [round(p / printable, 2) for p in paper]


def test_craft_warnings_name_real_shortfalls(cli, tmp_path):
    """On the stored solved designs: a strip or notch is reported only when it
    falls short of the 4 mm limit by more than a tenth of a millimetre (no
    "3.9 mm" for 3.94), notches apart from strips, each with where it is."""
    reported = []
    for design in SOLVED:
        done = run_cli(cli, "blueprint", design, "-o", tmp_path / f"{design.stem}.pdf")
        assert done.returncode == 0, done.stderr
        reported += [line for line in done.stderr.splitlines() if line.startswith("warning:")]
    sizes = [(kind, float(width)) for kind, width in
             re.findall(r"(is|has a notch) (\d+\.\d) mm wide near \(\d+\.\d, \d+\.\d\) mm on its sheet", "\n".join(reported))]
    assert len(sizes) == sum(1 for line in reported if " mm wide" in line)  # every one says where
    assert {kind for kind, _ in sizes} == {"is", "has a notch"}
    assert all(width <= 3.9 for _, width in sizes), sorted(sizes, key=lambda s: -s[1])[:3]  # 3.89 prints 3.9
