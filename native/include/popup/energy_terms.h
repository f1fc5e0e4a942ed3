// What evaluating a design's energy gives (energy.h): the published terms,
// what the search ranked by, and whether it stands. A header of its own so
// that the design file, which stores them, needs nothing of the evaluation.
#pragma once

namespace popup {

struct EnergyTerms {
  double E = 0.0, Ec = 0.0, Ea = 0.0, Ef = 0.0;
  // What the search ranks by: E, or the Seen sum (EnergyOptions::objective);
  // collisions and invalid designs score as for E.
  double objective = 0.0;
  // Seen only: each state's IoU once refined, estimated on the rasters.
  double seen_iou[2] = {0.0, 0.0};
  // Seen only: F (energy.h), Ef's paper inside a picture in either state
  // as a share of the pictures' mean area.
  double seen_flip = 0.0;
  bool collision_free = false;
  bool valid = true;
  // False when evaluation stopped early because the design could not beat
  // the bound it was given: E is then a lower bound and the collision check
  // (and perhaps Ec) was skipped.
  bool complete = true;
  // Normalised areas behind Ea, per state: redundant |S \ U| and unrepresented |U \ S|.
  double redundant[2] = {0.0, 0.0};
  double unrepresented[2] = {0.0, 0.0};
};

}  // namespace popup
