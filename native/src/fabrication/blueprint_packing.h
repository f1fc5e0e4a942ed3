// Packing the blueprint's pieces onto sheets by their shapes, not their
// boxes. Private to native/src/fabrication/blueprint*.
#pragma once

#include <vector>

#include "popup/blueprint.h"

namespace popup::blueprint_detail {

// The pieces (each settled: its box corner at the origin) onto as few sheets
// as it can, inside `area` (sheet mm), at least `gap` mm apart, turned as
// suits; each sheet's pieces in part order. Throws popup::Error when a piece
// fits no empty sheet.
std::vector<BlueprintPage> pack(const std::vector<Piece>& pieces, const Eigen::AlignedBox2d& area, double gap);

}  // namespace popup::blueprint_detail
