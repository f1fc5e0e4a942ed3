"""The printable blueprint: popup-book blueprint and the module's blueprint().
The PDF must render (pdftoppm) with the pages the layout reports, the SVG must
parse and hold its cut, fold and print layers, and bad input must say what is
wrong."""
import json
import re
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from conftest import EXAMPLES, FIGURE9, PM_ROOT, ROOT, run_cli, write_png_rgba

SVG = "{http://www.w3.org/2000/svg}"
INKSCAPE = "{http://www.inkscape.org/namespaces/inkscape}"
SAMPLES = [PM_ROOT, FIGURE9, ROOT / "blend_samples" / "designs" / "sm_on_vm.json",
           ROOT / "blend_samples" / "designs" / "pm_on_pm_opposite.json"]


def pdf_pages(pdf):
    """Pages of a PDF, by rendering every one of them (tiny, grey) with pdftoppm."""
    out = pdf.parent / (pdf.stem + "_render")
    done = subprocess.run(["pdftoppm", "-gray", "-r", "10", str(pdf), str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return sorted(pdf.parent.glob(out.name + "-*.pgm"))


def pgm(path):
    """A binary PGM as an array [rows, cols]."""
    data = path.read_bytes()
    fields = re.match(rb"P5\s+(\d+)\s+(\d+)\s+(\d+)\s", data)
    width, height = int(fields.group(1)), int(fields.group(2))
    return np.frombuffer(data[fields.end():fields.end() + width * height], dtype=np.uint8).reshape(height, width)


def render_rgb(pdf, page, dpi=40):
    """One page rendered in colour, as an array [rows, cols, 3]."""
    out = pdf.parent / f"{pdf.stem}_page{page}"
    done = subprocess.run(["pdftoppm", "-r", str(dpi), "-f", str(page), "-l", str(page), "-singlefile", str(pdf), str(out)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    data = (out.parent / (out.name + ".ppm")).read_bytes()
    fields = re.match(rb"P6\s+(\d+)\s+(\d+)\s+(\d+)\s", data)
    width, height = int(fields.group(1)), int(fields.group(2))
    return np.frombuffer(data[fields.end():fields.end() + 3 * width * height], dtype=np.uint8).reshape(height, width, 3)


def svg_layers(svg):
    root = ET.parse(svg).getroot()
    return {g.get("id"): g for g in root.findall(f"{SVG}g") if g.get(f"{INKSCAPE}groupmode") == "layer"}, root


@pytest.mark.parametrize("design", SAMPLES, ids=lambda p: p.stem)
def test_cli_writes_a_pdf_that_renders_and_a_layered_svg(cli, native, tmp_path, design):
    pdf, svg = tmp_path / "out.pdf", tmp_path / "out.svg"
    done = run_cli(cli, "blueprint", design, "-o", pdf, "--svg", svg)
    assert done.returncode == 0, done.stderr
    said = re.search(r"(\d+) pieces on (\d+) a4 sheets and (\d+) assembly pages? \((\d+) pages\)", done.stdout)
    assert said, done.stdout
    pieces, sheets, assembly, pages = map(int, said.groups())
    assert pages == sheets + assembly and assembly >= 1
    assert pieces == len(json.loads(native.read_design(str(design)))["patches"])
    rendered = pdf_pages(pdf)
    assert len(rendered) == pages
    for page in rendered:  # A4 at 10 dpi, with something drawn on it
        image = pgm(page)
        assert abs(image.shape[1] - 210 / 25.4 * 10) <= 1 and abs(image.shape[0] - 297 / 25.4 * 10) <= 1
        assert (image < 128).sum() > 20

    layers, root = svg_layers(svg)
    assert set(layers) == {"cut", "fold", "print"}
    assert [layers[k].get(f"{INKSCAPE}label") for k in ("cut", "fold", "print")] == ["cut", "fold", "print"]
    # One sheet group per sheet in each layer, and an Inkscape page for each.
    for layer in layers.values():
        assert len(layer.findall(f"{SVG}g")) == sheets
    assert len(root.findall(f".//{INKSCAPE}page")) == sheets
    cuts = [p for p in layers["cut"].iter(f"{SVG}path") if p.get("d").endswith("Z")]
    assert len(cuts) >= pieces  # every piece has a closed outline to cut
    folds = {p.get("stroke") for p in layers["fold"].iter(f"{SVG}path")}
    assert len(folds) == 2 and all(p.get("stroke-dasharray") for p in layers["fold"].iter(f"{SVG}path"))
    labels = [t.text for t in layers["print"].iter(f"{SVG}text")]
    for part in range(1, pieces + 1):
        assert str(part) in labels
    assert any("50 mm" in (t or "") for t in labels)


def test_letter_paper_and_the_module(native, tmp_path):
    pdf, svg = tmp_path / "fig.pdf", tmp_path / "fig.svg"
    result = native.blueprint(str(FIGURE9), str(pdf), str(svg), paper="letter", dpi=150)
    assert result["pdf"] == str(pdf) and result["svg"] == str(svg)
    assert result["pieces"] == len(json.loads(native.read_design(str(FIGURE9)))["patches"])
    assert result["paper"] == "letter"
    assert result["pages"] == result["sheets"] + result["assembly_pages"]
    rendered = pdf_pages(pdf)
    assert len(rendered) == result["pages"]
    image = pgm(rendered[0])
    assert abs(image.shape[1] - 8.5 * 10) <= 1 and abs(image.shape[0] - 11 * 10) <= 1
    root = ET.parse(svg).getroot()
    assert root.get("height") == "279.400mm"
    # Without an SVG path only the PDF is written.
    only = native.blueprint(str(PM_ROOT), str(tmp_path / "root.pdf"))
    assert only["svg"] == "" and only["paper"] == "a4" and (tmp_path / "root.pdf").exists()
    assert not list(tmp_path.glob("root*.svg"))


def test_painted_faces_are_printed(cli, tmp_path):
    """A texture beside the design is printed on its face: the page shows its colour."""
    design = json.loads(PM_ROOT.read_text())
    (tmp_path / "tex").mkdir()
    red = np.zeros((30, 100, 4), dtype=np.uint8)
    red[..., 0], red[..., 3] = 230, 255
    write_png_rgba(tmp_path / "tex" / "front.png", red)
    # Patch 1 is the root's T2, [-50, 50] x [-40, -10] in the flat layout.
    design["textures"] = [{"patch": 1, "face": "front", "path": "tex/front.png", "origin": [-50, -10], "size": [100, 30]}]
    path = tmp_path / "painted.json"
    path.write_text(json.dumps(design))
    pdf = tmp_path / "painted.pdf"
    done = run_cli(cli, "blueprint", path, "-o", pdf, "--dpi", "72")
    assert done.returncode == 0, done.stderr
    reds = 0
    for page in range(1, len(pdf_pages(pdf)) + 1):
        image = render_rgb(pdf, page).astype(int)
        reds += int(((image[..., 0] > 180) & (image[..., 1] < 60) & (image[..., 2] < 60)).sum())
    # 100 x 30 mm at 40 dpi is about 7400 pixels.
    assert 6000 < reds < 8500
    # Moved away from its textures, the design says which is missing.
    (tmp_path / "tex" / "front.png").unlink()
    done = run_cli(cli, "blueprint", path, "-o", tmp_path / "again.pdf")
    assert done.returncode == 1
    assert "texture" in done.stderr and "front.png" in done.stderr and "missing or not an image" in done.stderr


def test_help(cli):
    done = run_cli(cli, "blueprint", "--help")
    assert done.returncode == 0
    assert done.stdout.startswith("usage: popup-book blueprint DESIGN.json -o OUT.pdf [--svg OUT.svg] [--paper a4|letter] [--dpi N]")
    assert "blueprint DESIGN.json" in run_cli(cli, "--help").stdout


BAD = {
    "no -o": (["{design}"], 2, "blueprint needs -o OUT.pdf"),
    "two designs": (["{design}", "{design}", "-o", "{out}"], 2, "blueprint takes one design file"),
    "paper a3": (["{design}", "-o", "{out}", "--paper", "a3"], 2, "--paper takes a4 or letter, not 'a3'"),
    "dpi 10": (["{design}", "-o", "{out}", "--dpi", "10"], 2, "--dpi takes a whole number from 30 to 1200 dpi, not '10'"),
    "dpi abc": (["{design}", "-o", "{out}", "--dpi", "abc"], 2, "not 'abc'"),
    "unknown option": (["{design}", "-o", "{out}", "--scale", "2"], 2, "unknown option '--scale'"),
    "missing design": (["{missing}", "-o", "{out}"], 1, "cannot read design file"),
    "unwritable pdf": (["{design}", "-o", "{nowhere}"], 1, "does not exist (create it first)"),
}


@pytest.mark.parametrize("args, code, message", BAD.values(), ids=BAD.keys())
def test_bad_input(cli, tmp_path, args, code, message):
    subs = {"{design}": str(PM_ROOT), "{out}": str(tmp_path / "o.pdf"), "{missing}": str(tmp_path / "none.json"),
            "{nowhere}": str(tmp_path / "no" / "such" / "dir" / "o.pdf")}
    done = run_cli(cli, "blueprint", *[subs.get(a, a) for a in args])
    assert done.returncode == code, (done.stdout, done.stderr)
    assert done.stderr.startswith("popup-book: ") and message in done.stderr


def test_module_refuses_bad_input(native, tmp_path):
    with pytest.raises(native.PopupError, match="unknown paper 'a3': choose a4 or letter"):
        native.blueprint(str(PM_ROOT), str(tmp_path / "o.pdf"), paper="a3")
    with pytest.raises(native.PopupError, match="dpi must be 30 to 1200"):
        native.blueprint(str(PM_ROOT), str(tmp_path / "o.pdf"), dpi=5)
    with pytest.raises(native.PopupError, match="cannot read design file"):
        native.blueprint(str(tmp_path / "none.json"), str(tmp_path / "o.pdf"))
    not_json = tmp_path / "bad.json"
    not_json.write_text("{ no")
    with pytest.raises(native.PopupError, match="not valid JSON"):
        native.blueprint(str(not_json), str(tmp_path / "o.pdf"))
    assert not (tmp_path / "o.pdf").exists()


def test_too_large_a_design_names_the_piece(cli, tmp_path):
    design = json.loads(PM_ROOT.read_text())
    root = design["linkage_tree"]["nodes"][0]
    root["parameters"] = root["parameters"][:1] + [3 * v for v in root["parameters"][1:]]
    path = tmp_path / "big.json"
    path.write_text(json.dumps(design))
    done = run_cli(cli, "blueprint", path, "-o", tmp_path / "big.pdf", "--paper", "letter")
    assert done.returncode == 1, done.stdout
    assert re.search(r"piece \d+ \(.*\) needs [\d.]+ x [\d.]+ mm, more than the 195.9 x 247.4 mm printable on letter",
                     done.stderr), done.stderr
    assert "choose larger paper" in done.stderr
