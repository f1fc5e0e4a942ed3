// What the optimiser searches: configurations (linkage trees without their
// numbers) and, for each, a vector of genes in [0, 1] that decodes into the
// tree's parameters. One gene per parameter, so a configuration has exactly
// the paper's dimension; the decoding places each node relative to what it
// hangs on (a child's first hinge on its parent's hinge segment, an
// extended patch around its host patch, a slide inside its patches), so
// that most gene vectors give a valid pop-up.
#pragma once

#include <functional>
#include <random>
#include <string>
#include <vector>

#include "popup/linkage_tree.h"
#include "popup/mechanism.h"

namespace popup {

// One node of a configuration: everything but the numbers.
struct NodeSpec {
  NodeType type = NodeType::PM;
  int parent = -1;
  LinkageKind linkage = LinkageKind::Root;
  int parent_hinge = 0;
  int host_patch = 0;
  int slit_patch = 0;
  bool reverse = false;
  int ep_vertices = 0;  // EP only, 3..6
};

struct Configuration {
  std::vector<NodeSpec> nodes;
  // Which of the search's placements of the target picture the tree is
  // scored on (solver.h, target_shifts); 0 is where place_on_page put it.
  int placement = 0;

  int gene_count() const;
  int mechanism_count() const;  // PM, VM and SM nodes
  int extended_count() const;
  // First gene of each node.
  std::vector<int> gene_offsets() const;
  // A short readable form of the tree: "PM | PM@0h1inner | EP@0T3x6".
  std::string describe() const;
  // A canonical key: the tree's form and, but for the first, its placement.
  std::string key() const;
};

int gene_count(const NodeSpec& spec);

// Ranges of the search, from the size of the patterns.
struct SearchSpace {
  double size_mm = 100.0;  // the larger extent of the two pattern shapes
  // An EP on the ground lies on the page, so it may reach past the ground's
  // hinge lines (mechanism.h): its star spans up to this share of size_mm
  // around the ground's middle; 0 keeps it between them like any EP. On the
  // nine bench pairs over seeds 1-6 the fast preset's mean IoU is 0.855 at
  // 0.9 against 0.814 at 0, with 40 of 108 states under 0.85 against 61
  // (0.6 did as well as 0.9 on seed 1).
  double ground_reach = 0.9;
  PullTabOptions pull_tab;
};

// Decodes genes into a linkage tree; throws popup::Error when a part the
// next node hangs on is itself invalid.
LinkageTree decode(const Configuration& configuration, const std::vector<double>& genes, const SearchSpace& space);

// The genes of an EP (`spec`, whose host is in `layout`, the mechanism it is
// added to) aimed by a gain over the host's flat frame: each vertex of the
// star, at its own angle, reaches out as far as the gain summed along its
// ray is largest (the least radius where nothing pays).
std::vector<double> aimed_extended_genes(const NodeSpec& spec, const Mechanism& layout, const SearchSpace& space,
                                         const std::function<double(const Vec2&)>& gain);

// Every configuration one node larger than `c` within the limits: an EP on
// any mechanism patch, a PM or VM on any hinge by each linkage kind that
// fits it, a slide on any mechanism with any pair of its patches.
std::vector<Configuration> expansions(const Configuration& c, int max_mechanisms, int max_extended,
                                      int ep_vertices = 6);

}  // namespace popup
