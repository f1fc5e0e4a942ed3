// Drawing a blueprint layout (blueprint.h): a PDF through cairo, every
// sheet with its scale bar and legend, then the assembly pages; and an SVG
// of the sheets in three layers (cut, fold, print) for cutting machines.
#pragma once

#include <string>

#include "popup/blueprint.h"

namespace popup {

// `title` names the design on every sheet. Throws popup::Error when a file
// cannot be written or a texture cannot be read.
void write_blueprint_pdf(const Blueprint& blueprint, const std::string& path, const std::string& title);
// Sheets side by side on one canvas, each an Inkscape page; no assembly pages.
void write_blueprint_svg(const Blueprint& blueprint, const std::string& path, const std::string& title);

// Reads the design file (its textures resolve relative to it), lays it out
// and writes the PDF, and the SVG unless `svg_path` is empty.
Blueprint make_blueprint(const std::string& design_path, const std::string& pdf_path, const std::string& svg_path,
                         BlueprintOptions options = {});

}  // namespace popup
