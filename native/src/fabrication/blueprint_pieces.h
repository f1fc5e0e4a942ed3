// The blueprint's pieces (blueprint.h tells how the model is made from
// them): each patch as printed paper, its front and reverse folded on a
// free edge (or apart, or one layer for duplex), with its tabs, glue marks,
// folds, slits and the outline to cut, turned to its smallest box. Private
// to native/src/fabrication/blueprint*.
#pragma once

#include <string>
#include <vector>

#include "blueprint_joints.h"
#include "popup/design_file.h"

namespace popup::blueprint_detail {

class PieceMaker {
 public:
  explicit PieceMaker(const BlueprintJoints& made);

  // The piece of a patch, at most `width` x `height` mm with its caption;
  // its front and reverse as two pieces when even apart they fit no sheet
  // together. Throws popup::Error when a face alone does not fit.
  std::vector<Piece> make_pieces(int patch, double width, double height) const;

  // What a person could not cut as printed (CraftLimits): strips narrower
  // than a knife cuts cleanly, holes too small to cut, outlines that touch
  // themselves (the knife cannot follow them).
  std::vector<std::string> craft_problems(const Piece& piece) const;

 private:
  const BlueprintJoints& plan;
  const Mechanism& m;
  const BlueprintOptions& options;
  const std::vector<Joint>& joints;
  const std::vector<int>& part_of;

  // The edges of a patch that hinges, tabs or flat tabs use.
  std::vector<Segment> busy_segments(int patch) const;
  // `fold_edge`: the patch edge the reverse is mirrored across, or kSingle, kApart or kDuplex.
  Piece build_piece(int patch, int fold_edge) const;
  // Turns the piece to its smallest bounding box that fits (landscape
  // preferred, for shelves), puts its caption above, and moves its box's
  // corner to the origin.
  void orient(Piece& piece, double width, double height) const;
};

// The design's painted textures (paths relative to `directory`) onto the
// piece's faces, and onto its tabs those of the faces they cover.
void attach_textures(Piece& piece, const std::vector<TextureFile>& textures, const std::string& directory);

}  // namespace popup::blueprint_detail
