// Shape-context matching cost (Belongie, Malik, Puzicha 2002): the contour
// term Ec of the energy (paper section 4.2.1, DESIGN.md "Energy").
//
// An outline is sampled evenly by arc length; each sample gets a log-polar
// histogram of where the other samples lie; two outlines are matched one to
// one (optimal assignment) on the chi-squared distance between histograms,
// and the cost is the mean matched distance, in [0, 1].
//
// Invariant to translation and scale (distances are divided by the mean
// pairwise distance of the samples), to the vertex order's start and
// orientation; not to rotation: the angular bins are measured in the page
// frame, because the patterns are upright.
//
// Built to be called very often: the descriptor of a fixed pattern is made
// once and matched against many outlines. Everything is a pure function of its
// arguments (no global state), so it is safe to call from several threads.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "popup/geometry.h"

namespace popup {

struct ShapeContextOptions {
  // Points sampled along each outline (the paper uses 100).
  int samples = 100;
  int radial_bins = 5;
  int angular_bins = 12;
  // Log-polar range, relative to the mean pairwise distance of the samples.
  // Samples nearer than inner_radius count in the innermost ring.
  double inner_radius = 0.125;
  double outer_radius = 2.0;
  // Soft binning shares each sample between the two nearest bins in log
  // radius and in angle (bilinearly), so that the cost changes continuously
  // with the outline, which the optimiser needs: with hard bins (Belongie's
  // original) a sample crossing a bin edge makes the cost jump (measured: up
  // to 4e-4 for a 1e-3 change of an outline, against 2e-5 soft). Soft bins
  // fade out over the half ring past outer_radius.
  bool soft_bins = true;
};

// `samples` points evenly spaced by arc length along the closed polygon,
// counter-clockwise whatever the polygon's orientation, the first one at the
// point of the outline nearest the bounding box's lower-left corner (ties:
// the lower, then the more leftward point). So a polygon gives the same
// points whatever vertex its list starts at and whichever way it turns, and
// for a convex outline the start moves continuously as the outline deforms.
// Throws popup::Error for fewer than 3 vertices, non-finite coordinates, zero
// area or samples < 3.
std::vector<Vec2> sample_contour(const Polygon2& polygon, int samples);

// A sampled outline with everything about it that matching needs.
struct ShapeDescriptor {
  ShapeContextOptions options;  // what it was made with; matching needs equal ones
  std::vector<Vec2> points;     // the samples (page frame), as sample_contour gives them
  double mean_distance = 0.0;   // mean pairwise distance of the samples: the scale unit
  // One row per sample, one column per bin (ring-major: ring * angular_bins +
  // sector; sector 0 starts at +x and sectors go counter-clockwise); each row
  // sums to 1. Column-major, so a bin over all samples is contiguous.
  Eigen::MatrixXf histograms;
  // Each row summed in bin order in float, so that the parts of two equal
  // rows cancel exactly and identical shapes cost exactly 0.
  Eigen::VectorXf row_sums;
  // The nonzero bins of each row (compressed rows): row i's bins are
  // nonzero_bins[nonzero_begin[i] .. nonzero_begin[i + 1]), increasing.
  std::vector<int> nonzero_begin;
  std::vector<int> nonzero_bins;
};

// Throws popup::Error for a degenerate outline (see sample_contour) or
// invalid options.
ShapeDescriptor describe_shape(const Polygon2& outline, const ShapeContextOptions& options = {});

// Mean chi-squared distance over the optimal one-to-one matching of the two
// descriptors' samples: 0 for identical shapes, at most 1. Symmetric up to
// float rounding. Throws popup::Error unless both were made with the same
// options.
double shape_context_cost(const ShapeDescriptor& a, const ShapeDescriptor& b);
double shape_context_cost(const Polygon2& a, const Polygon2& b, const ShapeContextOptions& options = {});

}  // namespace popup
