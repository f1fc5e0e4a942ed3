// Painting a design file: reads the design's pictures, paints every face
// (painting.h) and the page, writes the images as PNGs beside the output
// design ("<stem>_textures/") and the design with its `textures` entries.
// Shared by `popup-book paint` and the Python module.
#pragma once

#include <string>

#include "popup/painting.h"

namespace popup {

struct PaintedDesign {
  int faces = 0;           // face textures written (the page's not counted)
  std::string folder;      // where the images are
};

PaintedDesign paint_design_file(const std::string& design_path, const std::string& out_path,
                                const PaintOptions& options = {});

}  // namespace popup
