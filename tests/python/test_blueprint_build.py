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
from seen_from_above import inside_polygon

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
                             "--seed", "2"], capture_output=True, text=True, timeout=600)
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


def read_pgm(path):
    """A binary 8-bit PGM (pdftoppm -gray) as a rows x columns array."""
    data = path.read_bytes()
    magic, width, height, depth, pixels = data.split(maxsplit=4)
    assert magic == b"P5" and depth == b"255"
    return np.frombuffer(pixels[:int(width) * int(height)], dtype=np.uint8).reshape(int(height), int(width))


def longest_run(line):
    """(length, start) of the longest stretch of True in a 1-D bool array."""
    padded = np.concatenate(([False], line, [False])).astype(np.int8)
    starts, ends = np.flatnonzero(np.diff(padded) == 1), np.flatnonzero(np.diff(padded) == -1)
    if not len(starts):
        return 0, 0
    k = int(np.argmax(ends - starts))
    return int(ends[k] - starts[k]), int(starts[k])


def test_the_book_page_diagram_shows_what_goes_onto_the_page_with_the_ground(laid_out, tmp_path):
    """On the printed assembly page, read back as pixels: where paper glued
    under the ground reaches past it, the diagram shows that paper (pale),
    so a person sees where it lands on the book page; the page around it
    stays white and the ground grey."""
    design_path, pdf, _, done = laid_out
    design = json.loads(design_path.read_text())
    polygons = {p["id"]: p["polygon"] for p in design["patches"]}
    for o in design.get("outlines", []):
        polygons[o["patch"]] = o["polygon"]
    ground = next(p for p in design["patches"] if p["role"] == "ground")
    under = [p["id"] for p in design["patches"] if p["role"] == "extended" and p["body"] == ground["body"]]
    assert under, "these tests need paper glued under the ground"
    sheets = int(re.search(r"on (\d+) a4 sheets", done.stdout).group(1))
    subprocess.run(["pdftoppm", "-gray", "-r", "300", "-f", str(sheets + 1), "-l", str(sheets + 1), str(pdf),
                    str(tmp_path / "assembly")], check=True)
    page = read_pgm(next(tmp_path.glob("assembly*.pgm")))
    # The book page's outline: the longest black lines in the sheet's upper
    # half, each way. The pull-tab's handle may lie across one edge and
    # break its line, so the page's corners come from the edges met whole.
    dark = page[:page.shape[0] // 2] < 80
    rows, columns = [longest_run(line) for line in dark], [longest_run(line) for line in dark.T]
    widest = max(n for n, _ in rows)
    tallest = max(n for n, _ in columns)
    horizontal = [(y, start) for y, (n, start) in enumerate(rows) if n >= 0.95 * widest]
    vertical = [(x, start) for x, (n, start) in enumerate(columns) if n >= 0.95 * tallest]
    if vertical[-1][0] - vertical[0][0] > horizontal[-1][0] - horizontal[0][0]:  # both sides whole
        left, right = vertical[0][0], vertical[-1][0]
        top = vertical[0][1]
        bottom = top + tallest - 1
    else:  # the top and bottom whole
        top, bottom = horizontal[0][0], horizontal[-1][0]
        left = horizontal[0][1]
        right = left + widest - 1
    px_per_mm = (right - left) / design["page"]["width"]
    assert abs((bottom - top) / px_per_mm - design["page"]["height"]) < 1.0

    def shade(xs, ys):
        return page[np.round(0.5 * (top + bottom) - ys * px_per_mm).astype(int),
                    np.round(0.5 * (left + right) + xs * px_per_mm).astype(int)]

    # Page points 2 mm clear of every outline (its stroke, and most labels).
    xs, ys = np.meshgrid(np.arange(-100, 100, 0.5), np.arange(-100, 100, 0.5))
    near = lambda poly: np.any([inside_polygon([(x + dx, y + dy) for x, y in poly], xs, ys)
                                != inside_polygon(poly, xs, ys) for dx, dy in ((2, 0), (-2, 0), (0, 2), (0, -2))], axis=0)
    on_ground = inside_polygon(polygons[ground["id"]], xs, ys)
    clear = ~near(polygons[ground["id"]])
    under_inside = np.zeros(xs.shape, dtype=bool)
    for patch in under:
        under_inside |= inside_polygon(polygons[patch], xs, ys)
        clear &= ~near(polygons[patch])
    clear &= (np.abs(xs) > 2) & (np.abs(ys) > 2)  # off the dashed lines through the centre
    past = clear & under_inside & ~on_ground
    assert past.sum() > 100, "no paper under the ground reaches past it here: pick another seed"
    assert np.mean((shade(xs[past], ys[past]) > 225) & (shade(xs[past], ys[past]) < 252)) > 0.95
    assert np.mean(np.abs(shade(xs[clear & on_ground], ys[clear & on_ground]).astype(int) - 209) < 8) > 0.95
    beside = [p["id"] for p in design["patches"] if p["role"] == "tab"]  # a pull-tab piece may lie on the page too
    bare = clear & ~under_inside & ~on_ground & (np.abs(xs) < 95) & (np.abs(ys) < 95)
    for patch in beside:
        bare &= ~inside_polygon(polygons[patch], xs, ys) & ~near(polygons[patch])
    assert np.mean(shade(xs[bare], ys[bare]) > 250) > 0.97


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
