// From two picture files to a finished design: load and place the pictures,
// solve, simulate the best design, refine its patches (refinement.h) and
// score the refined design again. The command line and the Python module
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
