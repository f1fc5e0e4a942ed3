// The printable blueprint (paper section 4.5) as pure geometry: every patch
// as a piece of paper on a printed sheet, at true scale (sheet millimetres,
// origin at the sheet's top-left corner, x right, y down, as printers and
// cutting machines read a page). The writers (blueprint_writer.h) only draw it.
//
// How the model is made from the pieces:
//   - Every patch but the ground is printed once as a two-sided piece: its
//     front and, mirrored across one of its free edges (the mountain fold),
//     its reverse. Folded there and glued blank side to blank side, it shows
//     both faces with no duplex printing.
//   - The ground patch is the book page: it is printed front only, to be glued
//     onto the page where the assembly page's diagram shows. A design with
//     parts that swing below its ground (solved without ground collision) is
//     built free-standing instead: its ground is glued onto nothing, and the
//     assembly page says so.
//   - A hinge becomes a trapezoidal glue tab on one of its two patches,
//     creased along the hinge (a valley fold) and glued onto the other patch
//     at the mark with the same label. The tab hangs on the half of the piece
//     whose blank side then faces the glue, and the mark sits on the face the
//     carrier folds towards as the mechanism opens (from design.motion).
//   - A patch glued onto another (extended patches, the first two patches of
//     a hinged child mechanism, the pull-tab's) is glued flat at a marked
//     area; one that only extends its host across a hinge line gets a flat
//     tab instead, pushed through a slit in the host for an opposite hinge
//     linkage, where the child's plane crosses the parent's.
//   - A hinge between two glued patches whose hosts are hinged together is
//     made by those hosts: it needs no tab. One with no room for a tab at
//     least CraftLimits::min_tab_depth_mm deep is taped.
//   - No glue closes a slit: tabs keep clear of every slit on the piece they
//     are glued onto, and a glued area is cut back from the slits it covers
//     (refused, with the reason, when too little of it is left).
//   - A patch whose doubled piece fits no sheet, or that has no free edge to
//     fold on, is printed with its reverse beside it, apart, to glue on by eye.
//   - Slide patches pass through slits cut at least as long as the slide
//     patch is wide, plus clearance at each end.
// Part numbers follow the building order (blueprint_assembly): the ground,
// then pieces glued under it, then each piece once one it joins is on, a
// piece glued over another's glue area after that one.
#pragma once

#include <string>
#include <vector>

#include "popup/craft_limits.h"
#include "popup/design_file.h"

namespace popup {

enum class Paper { A4, Letter };
const char* to_string(Paper paper);
Paper paper_from_string(const std::string& name);  // "a4" or "letter"; throws popup::Error

struct BlueprintOptions {
  Paper paper = Paper::A4;
  double margin_mm = 10.0;         // blank border the printer may not reach
  double footer_mm = 12.0;         // band above the bottom margin: scale bar and legend
  double gap_mm = 4.0;             // between pieces on a sheet
  double tab_depth_mm = 8.0;       // how far a glue tab reaches from its hinge
  double tab_angle_deg = 55.0;     // angle of a tab's slanted sides to its hinge
  double slit_clearance_mm = 1.0;  // a slit reaches this far past what passes through it
  double slit_inset_mm = 3.0;      // an opposite linkage's slit, from the hinge line
  int dpi = 300;                   // printed textures are resampled to at most this
  // Where the design's texture paths are relative to (its file's folder).
  std::string texture_directory;
  // Pieces one layer thick, printed on both sides of the paper (fronts on the
  // front, reverses registered on the back) rather than folded double.
  bool duplex = false;
  // The smallest tab, strip, hole and text a person can make and read.
  CraftLimits craft;

  void validate() const;  // throws popup::Error naming the option
};

// A map of the plane: sheet = linear * flat + offset.
struct Affine2 {
  Eigen::Matrix2d linear = Eigen::Matrix2d::Identity();
  Vec2 offset = Vec2::Zero();
  Vec2 operator()(const Vec2& p) const { return linear * p + offset; }
  Affine2 operator*(const Affine2& inner) const { return {linear * inner.linear, linear * inner.offset + offset}; }
};

enum class FoldKind { Mountain, Valley };
const char* to_string(FoldKind kind);

struct Segment {
  Vec2 a = Vec2::Zero(), b = Vec2::Zero();
  double length() const { return (b - a).norm(); }
};

struct FoldLine {
  Segment line;
  FoldKind kind = FoldKind::Valley;
};

// One face of a patch as printed.
struct PieceFace {
  int face = 1;          // +1 the patch's front, -1 its back
  Polygon2 outline;      // the patch polygon on the sheet
  Affine2 from_flat;     // the patch's flat layout to the sheet (a mirror for the back)
  // Its painted texture, when the design has one: the image file and where
  // its top-left corner and size lie in the flat layout (mm).
  std::string texture;
  Vec2 texture_origin = Vec2::Zero(), texture_size = Vec2::Zero();
};

// A flap on a piece, glued onto another piece at the mark of the same label.
struct GlueTab {
  std::string label;
  Polygon2 outline;      // on the sheet; edge 0 -> 1 is the base on the piece
  Segment base;
  int hinge = -1;        // the hinge it makes; -1 for a flat tab joining a glued patch
  int destination_part = 0;
  // Glued in place, the tab shows over a face of the patch it is glued on:
  // that face's painted texture, printed on it, hides it (none for a tab
  // through a slit). `from_destination` maps that patch's flat layout here.
  int destination_patch = -1, destination_face = 1;
  bool covers_face = false;
  int side = 1;          // duplex: the side of the sheet its face shows on, -1 the back
  Affine2 from_destination;
  std::string texture;
  Vec2 texture_origin = Vec2::Zero(), texture_size = Vec2::Zero();
};

// Where something is glued onto this piece.
struct GlueMark {
  std::string label;
  Polygon2 outline;
  int from_part = 0;
  bool underneath = false;  // on the face this sheet does not print (the ground's back)
  bool own = false;         // this piece's own area, glued onto piece `from_part`
  int side = 1;             // duplex: the side of the sheet it is printed on, -1 the back
};

struct SlitCut {
  Segment line;
  int slide_patch = -1;  // -1: the slit a flat tab passes through (opposite linkage)
  double needed_mm = 0;  // the width of what passes through
  std::string tab_label;  // the flat tab that passes through (slide_patch -1), glued just beyond it
};

struct Piece {
  int part = 0;          // 1 is the ground
  int patch = -1;
  std::string name;      // "PM 0 T2", "EP 5", "SM 3 slide", "pull-tab T3"
  std::vector<PieceFace> faces;  // front, then reverse (the ground: front only)
  // Duplex: the reverse, on the sheet's other side over the same paper as
  // faces[0] (as seen through the sheet; the writer mirrors it).
  std::vector<PieceFace> back_side;
  std::vector<GlueTab> tabs;
  std::vector<FoldLine> folds;
  std::vector<GlueMark> marks;
  std::vector<SlitCut> slits;
  std::vector<Segment> flap_edges;  // where a flat tab leaves the piece (no fold)
  std::vector<Polygon2> cut;        // closed outlines to cut along
  // Printed with its reverse apart: crosses at the same points of the patch
  // on both faces, to line them up when gluing them back to back.
  std::vector<Vec2> registration;
  Vec2 caption_at = Vec2::Zero();   // left end of the caption's baseline
  Eigen::AlignedBox2d bounds;       // everything above, with the caption
};

struct BlueprintPage {
  std::vector<Piece> pieces;
};

// One step of the build, in the order it can be done.
struct AssemblyStep {
  int part = 0;                     // the piece this step puts on; 0 for none
  bool ground_onto_page = false;    // the ground (with what is under it) goes onto the book page
  std::vector<std::string> joints;  // labels of the tabs and glue areas joined in this step
  std::vector<int> threaded;        // slide pieces threaded through their slits in this step
  std::string text;                 // as printed, with its number
};

// Something a person could not cut, fold or glue as printed (CraftLimits).
struct CraftProblem {
  int part = 0;
  std::string message;
};

struct Blueprint {
  Paper paper = Paper::A4;
  double width_mm = 0, height_mm = 0, margin_mm = 0, footer_mm = 0;
  int dpi = 300;
  std::vector<BlueprintPage> pages;
  // The book page and where the ground piece goes on it (page frame, mm,
  // origin at the page centre, y up).
  double book_width_mm = 0, book_height_mm = 0;
  Polygon2 ground_on_page;
  // The pieces that go onto the book page with the ground: those glued under
  // it (where they reach past it, the diagram shows them) and those laid
  // beside it; in the same frame.
  struct PieceOnPage {
    int part = 0;
    Polygon2 outline;
  };
  std::vector<PieceOnPage> with_ground_on_page;
  bool duplex = false;  // every sheet has a back page (BlueprintOptions::duplex)
  // No page under the ground: parts swing below it (see the header comment).
  bool free_standing = false;
  // Hinges with no room for a glue tab: the assembly pages say to tape them.
  std::vector<int> taped_hinges;
  std::vector<AssemblyStep> steps;
  // Narrow strips, small holes and self-touching outlines in the pieces.
  std::vector<CraftProblem> craft_problems;
  double min_text_mm = 2.0;
  // The assembly instructions, already split into printed pages of lines:
  // a title, then (first page only) the book-page diagram, then the lines.
  std::vector<std::vector<std::string>> assembly_pages;
  double assembly_title_mm = 12.0, assembly_diagram_mm = 70.0, assembly_line_mm = 4.8;

  int page_count() const { return static_cast<int>((duplex ? 2 : 1) * pages.size() + assembly_pages.size()); }
  int piece_count() const;
  // The printable area for pieces: inside the margins, above the footer.
  Eigen::AlignedBox2d printable() const;
  // The paper of the pieces (faces and tabs) over the printable area of the
  // sheets: how full they are, 0..1.
  double fill() const;
};

Blueprint layout_blueprint(const Design& design, const BlueprintOptions& options = {});

// Area shared by two simple polygons (either may be non-convex).
double overlap_area(const Polygon2& a, const Polygon2& b);

}  // namespace popup
