// The design file: the contract every other part reads (JSON, millimetres,
// page centre at the origin, x right, y up, z out of the page).
//
//   format "popup-book/design", version 1, units "mm"
//   page {width, height}
//   patterns {source, target}: {path, bounds [xmin, ymin, xmax, ymax]}
//   options {ground_collision, ...}: what the design was made with
//   linkage_tree {nodes [{id, type, parent, linkage, parent_hinge,
//                 host_patch, slit_patch, reverse, parameters}], pull_tab}
//   patches [{id, name, role, node, index, body, glued_to, polygon}]  (derived;
//            name: what the user sees, patch.h)
//   hinges [{id, patches [i, j], line [[x, y], [x, y]], node, index}]
//   slits [{patch, slide_patch, line}]
//   motion {t [...], poses [[16 numbers row-major per patch] per t]}
//   energy {E, Ec, Ea, Ef, collision_free}                      (once solved)
//   alternatives [{energy, configuration, linkage_tree, outlines, fidelity}],
//            ranked after the design; solve {preset, evaluations, ...}
//   textures [{patch, face, path, origin, size}]                (once painted)
//   outlines [{patch, polygon}]      replacing the tree's outline of a patch
//   refinement {before, after, cropped_patches, kept_whole, removed_mm2} (once refined)
//   fidelity {iou, redundant_share, unrepresented_share}: per flat state,
//            what a reader sees against the picture (fidelity.h)
//
// Every number read is checked against the range the model honours (the
// page 50..1000 mm a side, coordinates within kMaxDesignCoordinateMm of the
// page centre, whole numbers within their kind's range, the tree no larger
// than solve designs), and the text itself before it is parsed (its size, its
// nesting, its numbers), so that a hostile file is refused with its place
// named rather than crashing or exhausting memory.
//
// The linkage tree is the source of truth: reading rebuilds the patches,
// hinges and slits from it, replaces the outlines the file gives
// (patch_outline.h: refinement, hand edits) and refuses a file whose stored
// geometry does not match, saying what and where (unless told the caller
// recomputes them).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "popup/energy_terms.h"
#include "popup/fidelity.h"
#include "popup/mechanism.h"
#include "popup/motion.h"
#include "popup/page.h"
#include "popup/patch_outline.h"

namespace popup {

struct Pattern;  // pattern.h

// Larger design files are refused unread.
constexpr std::size_t kMaxDesignFileBytes = std::size_t{256} << 20;
// Arrays and objects nested deeper are refused (a design nests 7 deep).
constexpr int kMaxDesignNesting = 64;
// No coordinate, length or angle (degrees) of a design lies further out: twice
// the largest page.
constexpr double kMaxDesignCoordinateMm = 2.0 * kMaxPageMm;

struct PatternReference {
  std::string path;
  Eigen::Vector4d bounds = Eigen::Vector4d::Zero();
};

// What the search was asked for (design_from_pictures.h), as solve records it.
struct SearchRequest {
  std::string preset;  // "fast" or "paper"
  std::uint64_t seed = 0;
  int max_mechanisms = 0;
  int max_extended = 0;
  int alternatives = 0;
  double time_limit_s = 0.0;  // 0: none
  bool refine = true;
  std::optional<double> target_shift_mm;  // none in older designs, whose pictures stayed in place
};

// What a design was made with ("options"): a hand-built design says only
// whether the page is an obstacle.
struct MadeWith {
  bool ground_collision = false;
  std::optional<SearchRequest> search;  // designs that solve made
};

// What the search did ("solve"); older designs may lack some members, read
// as their defaults.
struct SolveSummary {
  std::string preset, configuration, device;
  long long evaluations = 0;
  long long repeats = 0;
  long long configurations = 0;
  double seconds = 0.0;
  double evaluations_per_second = 0.0;
  bool cancelled = false;
  bool timed_out = false;
};

// A ranked alternative to the design ("alternatives"), as the search
// returned it once simulated, refined and measured.
struct Alternative {
  EnergyTerms energy;  // the search's, like the design's
  std::string configuration;  // Configuration::describe()
  LinkageTree tree;
  Outlines outlines;  // its refined patches
  std::optional<Fidelity> fidelity;
  // Its target picture's bounds on the page, where the search placed it
  // elsewhere than the design's; none: the design's.
  std::optional<Eigen::Vector4d> target_bounds;
};

// One face's texture ("textures"), written by `popup-book paint`.
struct TextureFile {
  int patch = -1;  // -1 (null in the file): the page under the pop-up, in page coordinates
  int face = 1;    // 1 the front ("front"), -1 the back ("back")
  std::string path;  // relative to the design file
  Vec2 origin_mm = Vec2::Zero();  // the image's top-left corner in the patch's flat frame
  Vec2 size_mm = Vec2::Zero();
};

// A patch whose cut refinement undid, and why.
struct KeptWhole {
  int patch = -1;
  std::string why;
};

// What refinement did ("refinement", refinement.h).
struct RefinementReport {
  CoverageAreas before, after;
  // Designs refined before the seen areas and the cuts undone were recorded
  // lack them: they are not written back as zeros and an empty list.
  bool seen_recorded = true;
  bool kept_whole_recorded = true;
  std::vector<int> cropped_patches;
  std::vector<KeptWhole> kept_whole;  // cuts undone, each for its patch alone
  double removed_mm2 = 0.0;
  // Patches first grown into paper inside both pictures, and the paper
  // added; designs refined before patches grew lack both.
  bool grown_recorded = true;
  std::vector<int> grown_patches;
  double added_mm2 = 0.0;
  // The refined patches' own energy ("energy"), where refinement cut any;
  // the design's stays the search's (design_from_pictures.h says why).
  std::optional<EnergyTerms> energy;
};

struct Design {
  double page_width_mm = 210.0;
  double page_height_mm = 210.0;
  std::optional<PatternReference> source, target;
  MadeWith options;
  LinkageTree tree;
  Mechanism mechanism;
  Motion motion;  // empty until simulated
  std::optional<EnergyTerms> energy;
  std::vector<Alternative> alternatives;  // ranked after the design
  std::optional<SolveSummary> solve;
  // One per face, and one for the page under the pop-up.
  std::vector<TextureFile> textures;
  // Outlines replacing the tree's for some patches; applied to `mechanism`.
  Outlines outlines;
  std::optional<RefinementReport> refinement;  // once refined
  // What a reader sees of each flat state (fidelity.h), for the patches as
  // they are (refined ones included).
  std::optional<Fidelity> fidelity;
};

// Rebuilds the mechanism from the tree (with the design's outlines) and
// samples its motion.
void simulate(Design& design, const MotionOptions& options = {});

nlohmann::json to_json(const Design& design);
nlohmann::json energy_to_json(const EnergyTerms& energy);
nlohmann::json tree_to_json(const LinkageTree& tree);
nlohmann::json outlines_to_json(const Outlines& outlines);
// What reading does with the stored patches, hinges, slits and motion.
enum class Derived {
  Verify,    // check them against the linkage tree and keep the motion
  Recompute  // ignore them: the caller rebuilds them (popup-book simulate)
};

// Parses design text, refusing (popup::Error naming `origin`, line and
// column) what is not JSON, is nested deeper than kMaxDesignNesting or holds
// a number no double can hold.
nlohmann::json parse_design_text(const std::string& text, const std::string& origin = "design");

// `origin` names the source in messages (a file name).
Design design_from_json(const nlohmann::json& json, const std::string& origin = "design",
                        Derived derived = Derived::Verify);
// Reading a file also computes a missing fidelity (older designs) when the
// design's pictures can be found.
Design read_design(const std::string& path, Derived derived = Derived::Verify);
void write_design(const Design& design, const std::string& path);

// The design's two pictures, placed where the design says they lie on the
// page; relative paths are tried as given, then beside the design
// (`design_dir`). Throws popup::Error when the design names none or one
// cannot be read.
std::pair<Pattern, Pattern> design_pictures(const Design& design, const std::string& design_dir);

}  // namespace popup
