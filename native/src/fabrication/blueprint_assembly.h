// The blueprint's assembly (paper section 4.5, and blueprint.h): the order
// in which the pieces can be put on, and the printed instructions, in that
// order, split into pages. Private to native/src/fabrication/blueprint*.
#pragma once

#include <vector>

#include "blueprint_joints.h"

namespace popup::blueprint_detail {

// How far below its ground the design swings (mm, 0 when nothing does), and
// the patch that goes deepest. Checked whatever the design's options say:
// an edited design may no longer keep above its page.
double depth_below_ground(const Design& design, int& deepest);

// The building order: the ground, then each time the first patch by
// priority (those in `early` first, then the design's order) that joins one
// already on, once what it is glued over is on and, for one in `late`,
// once every early one is.
std::vector<int> building_order(const Mechanism& m, const std::vector<bool>& early, const std::vector<bool>& late);

// The assembly steps, in building order (parts are numbered in it): each
// piece joined to those already on; the ground onto the book page once
// everything glued under it is on (never, for a free-standing build). Fills
// bp.steps and the text of bp.assembly_pages as one page.
void write_steps(Blueprint& bp, const BlueprintJoints& joints, const std::vector<int>& order, int ground, double below,
                 int deepest);

// Splits the assembly lines into printed pages `height` mm high (the first
// also holds the book-page diagram), closing the line spacing and shrinking
// the diagram a little rather than leave a last page of a few lines.
void paginate(Blueprint& bp, double height);

}  // namespace popup::blueprint_detail
