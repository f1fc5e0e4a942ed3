// The linkage tree (paper section 3.3): nodes are basic mechanisms (PM, VM,
// SM) and extended patches (EP); edges are linkages. The root is the
// mechanism the pull-tab drives; its first patch is the ground. EP and SM
// are leaves. A design's parameter vector is the concatenation of its nodes'
// parameters (paper section 3.4), and a hinge linkage stores the shared line
// once: a child PM or VM takes its first hinge line from its parent.
//
// Units: millimetres and degrees. Parameter order per node:
//   PM root   (12): line_angle, line_offset, d2, d3, then 8 vertex positions
//   PM child  (10): d2, d3, 8 vertex positions
//       h1 = {x : x.n = line_offset}, n = (cos line_angle, sin line_angle);
//       h2, h3 at distances d2, d3 from h1 along n, h4 at d3 - d2 (it
//       follows); the ground T1 lies between h1 and h4 on the +n side. Vertex
//       positions are two per hinge (h1 start, h1 end, h2 start, ...),
//       measured along the hinge direction (n turned a quarter clockwise) from
//       the foot of the page origin (root) or of the parent's line origin.
//   VM root   (13): apex_x, apex_y, h1_angle, beta, alpha, 8 vertex radii
//   VM child  (11): apex_position, beta, alpha, 8 vertex radii
//       h1 is a ray from the apex P (pyramidal vertex); h2 is at beta from
//       h1, h3 at beta + alpha, h4 at alpha (so angle(h1,h2) = angle(h3,h4)
//       = beta and angle(h1,h4) = angle(h2,h3) = alpha). Positive angles turn
//       counter-clockwise; a child's turn the way its linkage requires and
//       must be positive. Radii are distances from P along each ray.
//   SM        (5):  hinge_line, slit_line, hinge_start, hinge_end, length
//       lines parallel to a PM's hinges (distances from its h1 along n) or
//       rays through a VM's apex (angles from its h1); the slide patch is the
//       rectangle [hinge_start, hinge_end] x [0, length] from its hinge
//       towards the slit.
//   EP        (6..12): x1, y1, ..., at most 6 vertices, counter-clockwise.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace popup {

// The largest tree: what solve designs (SolveOptions' ranges) and what a
// design file may hold. The pull-tab is not a node.
constexpr int kMaxTreeMechanisms = 5;
constexpr int kMaxTreeExtendedPatches = 12;

enum class NodeType { PM, VM, SM, EP };
enum class LinkageKind { Root, Opposite, Inner, Supplemental, Slide, Extended };

const char* to_string(NodeType type);
const char* to_string(LinkageKind kind);
NodeType node_type_from_string(const std::string& name);       // throws popup::Error
LinkageKind linkage_kind_from_string(const std::string& name);  // throws popup::Error

struct LinkageNode {
  int id = 0;
  NodeType type = NodeType::PM;
  int parent = -1;  // index into LinkageTree::nodes; -1 for the root
  LinkageKind linkage = LinkageKind::Root;
  // Hinge linkages: the parent's hinge (1..4) that becomes this node's h1,
  // and the parent patch (1..4) at that hinge that carries this node's T1.
  int parent_hinge = 0;
  // Hinge linkages: see parent_hinge. SM: the patch carrying its hinge.
  // EP: the patch it is glued to.
  int host_patch = 0;
  int slit_patch = 0;    // SM: the patch holding its slit
  bool reverse = false;  // VM child: h1 runs against the parent hinge's direction
  std::vector<double> parameters;

  bool is_mechanism() const { return type == NodeType::PM || type == NodeType::VM; }
  bool is_hinge_linked() const {
    return linkage == LinkageKind::Opposite || linkage == LinkageKind::Inner ||
           linkage == LinkageKind::Supplemental;
  }
};

// The pull-tab: a small PM placed automatically on the root's hinge h4 by an
// opposite hinge linkage; pushing its handle in drives the transformation.
struct PullTabOptions {
  bool enabled = true;
  double throw_mm = 8.0;   // half the travel of the handle (the tab PM's a)
  double width_mm = 20.0;  // along the root's hinge
  double handle_mm = 20.0; // how far the handle reaches beyond the design
};

struct LinkageTree {
  std::vector<LinkageNode> nodes;
  PullTabOptions pull_tab;

  // Expected parameter count of a node in this tree (for EPs, its own count
  // if it is 6..12 and even).
  static int parameter_count(const LinkageNode& node);
  int parameter_count() const;
  Eigen::VectorXd encode() const;
  // Replaces every node's parameters from one vector; throws on a size mismatch.
  void decode(const Eigen::VectorXd& parameters);
  // Structural checks: one root PM or VM first, parents before children,
  // leaves only under mechanisms, linkage kinds and indices in range.
  // Throws popup::Error naming the node.
  void validate_structure() const;
  int mechanism_count() const;
  int extended_patch_count() const;
};

}  // namespace popup
