// From two picture files to a finished design: load and place the pictures,
// solve, then simulate and refine (refinement.h) each design the search
// returned, measure what a reader sees of it (fidelity.h) and rank them: the
// fast preset by its Seen objective with the refined designs' exact IoU, the
// paper preset by the published energy. The best is the design; the others
// are its alternatives, with their outlines and fidelity. The command line and the Python module
// both make their designs here.
#pragma once

#include <string>

#include "popup/design_file.h"
#include "popup/refinement.h"
#include "popup/solver.h"

namespace popup {

struct DesignOptions {
  SolveOptions solve;
  PageOptions page;
  bool refine = true;
  RefineOptions refinement;
};

// Throws popup::Error for unreadable pictures or when no valid design exists.
// The design's energy is the one the search ranked it by (before refinement,
// like its alternatives'); design.refinement says what refinement did and
// design.solve what the search did.
Design design_from_pictures(const std::string& source_path, const std::string& target_path,
                            const DesignOptions& options, const ProgressCallback& progress = {});

}  // namespace popup
