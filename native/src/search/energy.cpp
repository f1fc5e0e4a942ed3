#include "popup/energy.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "popup/craft_limits.h"
#include "popup/error.h"
#include "popup/motion.h"

namespace popup {

namespace {

// The frame: both shapes' bounding boxes and a margin around them.
Eigen::Vector4d frame_for(const Pattern& a, const Pattern& b, double margin_fraction) {
  Eigen::Vector4d box(1e300, 1e300, -1e300, -1e300);
  for (const Pattern* pattern : {&a, &b})
    for (const ShapePart& part : pattern->parts_mm())
      for (const Vec2& v : part.outline)
        box << std::min(box[0], v.x()), std::min(box[1], v.y()), std::max(box[2], v.x()), std::max(box[3], v.y());
  const double margin = margin_fraction * std::max(box[2] - box[0], box[3] - box[1]);
  return box + Eigen::Vector4d(-margin, -margin, margin, margin);
}

// The covered cells of flat state `state` outside its pattern that stay
// covered once refined: where some paper there is what the other state
// shows inside its pattern, a hinge strip or a slide patch (what
// refinement.h keeps, less its other craft limits).
long refined_redundant_cells(const Mechanism& m, const FlatLayout layouts[2], const VisibilityRaster rasters[2],
                             const std::vector<unsigned char> masks[2], int state) {
  const int other = 1 - state;
  const VisibilityRaster& view = rasters[state];
  const VisibilityRaster& there = rasters[other];
  const size_t n = m.patches.size();
  const std::vector<Pose> end = body_poses(m, 1.0);
  std::vector<Eigen::AlignedBox2d> boxes(n);
  std::vector<Pose> to_other(n);
  // Refinement keeps a strip of the craft limit's width along each hinge.
  const double strip = CraftLimits{}.min_strip_mm;
  std::vector<std::vector<const Hinge*>> hinges(n);
  for (const Hinge& h : m.hinges)
    for (int side = 0; side < 2; ++side)
      if (h.patches[side] >= 0) hinges[static_cast<size_t>(h.patches[side])].push_back(&h);
  for (size_t q = 0; q < n; ++q) {
    for (const Vec2& v : layouts[state].polygons[q]) boxes[q].extend(v);
    // Where a point of patch q seen here lies in the other state (the
    // untransformed state is the flat layout itself).
    const Pose& pose = end[static_cast<size_t>(m.patches[q].body)];
    to_other[q] = state == 0 ? pose : pose.inverse();
  }
  long kept = 0;
  for (int y = 0; y < view.height; ++y)
    for (int x = 0; x < view.width; ++x) {
      const size_t k = static_cast<size_t>(y) * view.width + x;
      if (view.patch[k] < 0 || masks[state][k]) continue;
      const Vec2 point = view.pixel_centre(x, y);
      bool needed = false;
      for (size_t q = 0; q < n && !needed; ++q) {
        if (boxes[q].isEmpty() || !boxes[q].contains(point) || !contains(layouts[state].polygons[q], point)) continue;
        // A slide patch counts whole. Refinement keeps only its spine and the
        // paper it shows, but counting it whole steers the search off slides
        // that show paper outside the pictures, and that measured better.
        needed = m.patches[q].role == PatchRole::Slide;
        if (needed) break;
        const Vec3 p = to_other[q] * lift(point);
        const Vec2 flat = state == 0 ? point : Vec2(p.x(), p.y());
        for (const Hinge* h : hinges[q]) needed = needed || distance_to_segment(flat, h->line[0], h->line[1]) <= strip;
        if (needed) break;
        const long cell = there.index_at(Vec2(p.x(), p.y()));
        if (cell < 0) continue;
        const size_t c = static_cast<size_t>(cell);
        needed = there.patch[c] == static_cast<int>(q) && masks[other][c];
      }
      kept += needed;
    }
  return kept;
}

}  // namespace

Polygon2 covered_outline(const VisibilityRaster& r) {
  cv::Mat mask(r.height, r.width, CV_8UC1);
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x) mask.at<unsigned char>(y, x) = r.at(x, y) >= 0 ? 255 : 0;
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  size_t best = contours.size();
  double best_area = 0.0;
  for (size_t i = 0; i < contours.size(); ++i) {
    const double area = std::abs(cv::contourArea(contours[i]));
    if (area > best_area) best_area = area, best = i;
  }
  Polygon2 outline;
  if (best == contours.size() || contours[best].size() < 3) return outline;
  for (const cv::Point& p : contours[best]) outline.push_back(r.pixel_centre(p.x, p.y));
  if (signed_area(outline) < 0) std::reverse(outline.begin(), outline.end());
  return outline;
}

EnergyModel::EnergyModel(const Pattern& source, const Pattern& target, const EnergyOptions& options)
    : options_(options), bounds_(frame_for(source, target, options.frame_margin)) {
  if (!(options.raster_mm > 0)) throw Error("energy raster resolution must be positive");
  width_ = std::max(1, static_cast<int>(std::ceil((bounds_[2] - bounds_[0]) / options.raster_mm)));
  height_ = std::max(1, static_cast<int>(std::ceil((bounds_[3] - bounds_[1]) / options.raster_mm)));
  const Pattern* patterns[2] = {&source, &target};
  for (int s = 0; s < 2; ++s) {
    masks_[s].assign(static_cast<size_t>(width_) * height_, 0);
    for (int y = 0; y < height_; ++y)
      for (int x = 0; x < width_; ++x) {
        const Vec2 p(bounds_[0] + (x + 0.5) * options.raster_mm, bounds_[3] - (y + 0.5) * options.raster_mm);
        masks_[s][static_cast<size_t>(y) * width_ + x] = patterns[s]->inside(p) ? 1 : 0;
      }
    pattern_cells_[s] = static_cast<long>(std::count(masks_[s].begin(), masks_[s].end(), 1));
    outlines_[s] = describe_shape(patterns[s]->outline_mm(), options.shape_context);
    // Distance to the boundary: to the nearest cell of the other kind.
    cv::Mat inside(height_, width_, CV_8UC1, masks_[s].data()), in_dist, out_dist;
    cv::distanceTransform(inside, in_dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    cv::distanceTransform(1 - inside, out_dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    boundary_distance_[s].resize(masks_[s].size());
    for (int y = 0; y < height_; ++y)
      for (int x = 0; x < width_; ++x)
        boundary_distance_[s][static_cast<size_t>(y) * width_ + x] =
            static_cast<float>(options.raster_mm * std::max(in_dist.at<float>(y, x), out_dist.at<float>(y, x)));
  }
}

int EnergyModel::cell_at(const Vec2& p) const {
  const int x = static_cast<int>(std::floor((p.x() - bounds_[0]) / options_.raster_mm));
  const int y = static_cast<int>(std::floor((bounds_[3] - p.y()) / options_.raster_mm));
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return -1;
  return y * width_ + x;
}

bool EnergyModel::inside(int state, const Vec2& p) const {
  const int k = cell_at(p);
  return k >= 0 && masks_[state][k];
}

double EnergyModel::boundary_distance(int state, const Vec2& p) const {
  const int k = cell_at(p);
  return k < 0 ? 1e300 : boundary_distance_[state][k];
}

bool EnergyModel::flat_layouts(const Mechanism& m, FlatLayout layouts[2], double& cell_area, EnergyTerms& terms) const {
  auto invalid = [&] {
    terms.valid = false;
    terms.E = terms.objective = kInvalidEnergy;
    return false;
  };
  const double total_area = picture_area(m);
  if (total_area <= 0) return invalid();
  cell_area = options_.raster_mm * options_.raster_mm / total_area;
  layouts[0] = flat_layout(m, FlatState::Untransformed);
  layouts[1] = flat_layout(m, FlatState::Transformed);
  // The tab is not part of the picture: leave it out of both states. The
  // rest must stay within the frame of the pictures.
  for (int st = 0; st < 2; ++st)
    for (size_t i = 0; i < m.patches.size(); ++i) {
      if (!is_picture(m.patches[i])) {
        layouts[st].polygons[i].clear();
        continue;
      }
      for (const Vec2& v : layouts[st].polygons[i])
        if (v.x() < bounds_[0] || v.y() < bounds_[1] || v.x() > bounds_[2] || v.y() > bounds_[3]) return invalid();
    }
  return true;
}

AreaCounts area_counts(const Mechanism& m, const FlatLayout layouts[2], const VisibilityRaster rasters[2],
                       const std::vector<unsigned char> masks[2]) {
  AreaCounts counts;
  for (int st = 0; st < 2; ++st) {
    const std::vector<unsigned char>& mask = masks[st];
    for (size_t k = 0; k < mask.size(); ++k) {
      const bool covered = rasters[st].patch[k] >= 0;
      counts.redundant[st] += covered && !mask[k];
      counts.unrepresented[st] += !covered && mask[k];
    }
  }
  // Flip term: material points visible at t = 0 (front up) whose patch ends
  // front up again and which are still visible there.
  const std::vector<Pose> end_poses = body_poses(m, 1.0);
  const VisibilityRaster& first = rasters[0];
  const VisibilityRaster& last = rasters[1];
  for (int y = 0; y < first.height; ++y)
    for (int x = 0; x < first.width; ++x) {
      const int p = first.at(x, y);
      if (p < 0 || layouts[1].face[p] < 0) continue;
      const Vec3 q = end_poses[m.patches[p].body] * lift(first.pixel_centre(x, y));
      const long k = last.index_at(Vec2(q.x(), q.y()));
      if (k < 0 || last.patch[static_cast<size_t>(k)] != p) continue;
      ++counts.same_side;
      if (masks[0][static_cast<size_t>(y) * first.width + x] || masks[1][static_cast<size_t>(k)])
        ++counts.same_side_in_pictures;
    }
  return counts;
}

void EnergyModel::add_area_terms(const AreaCounts& counts, double cell_area, EnergyTerms& terms) const {
  double ea = 0.0;
  for (int st = 0; st < 2; ++st) {
    terms.redundant[st] = static_cast<double>(counts.redundant[st]) * cell_area;
    terms.unrepresented[st] = static_cast<double>(counts.unrepresented[st]) * cell_area;
    ea += options_.redundant_weight * terms.redundant[st] + (1.0 - options_.redundant_weight) * terms.unrepresented[st];
  }
  terms.Ea = ea;
  terms.Ef = static_cast<double>(counts.same_side) * cell_area;
  if (options_.objective == Objective::Seen) {
    const double picture_cells = 0.5 * static_cast<double>(pattern_cells_[0] + pattern_cells_[1]);
    terms.seen_flip = picture_cells > 0 ? static_cast<double>(counts.same_side_in_pictures) / picture_cells : 0.0;
    for (int st = 0; st < 2; ++st) {
      const long shared = pattern_cells_[st] - counts.unrepresented[st];
      const long either = pattern_cells_[st] + counts.refined_redundant[st];
      terms.seen_iou[st] = either > 0 ? static_cast<double>(shared) / static_cast<double>(either) : 0.0;
    }
  }
  total(terms);
}

void EnergyModel::total(EnergyTerms& terms) const {
  const double ls = options_.shape_weight;
  terms.E = ls * (terms.Ec + terms.Ea) + (1.0 - ls) * terms.Ef;
  if (options_.objective == Objective::Published) {
    terms.objective = terms.E;
    return;
  }
  terms.objective = seen_objective(terms.seen_flip, terms.seen_iou, options_);
}

double seen_objective(double flip, const double iou[2], const EnergyOptions& options) {
  const double ls = options.shape_weight;
  return ls * options.seen_weight * ((1.0 - iou[0]) + (1.0 - iou[1])) + (1.0 - ls) * flip;
}

std::optional<ShapeDescriptor> EnergyModel::describe_covered(const VisibilityRaster& raster) const {
  // An outline too thin to describe (a sliver of a few cells) matches nothing.
  const Polygon2 outline = covered_outline(raster);
  if (outline.size() < 3) return std::nullopt;
  try {
    return describe_shape(outline, options_.shape_context);
  } catch (const Error&) {
    return std::nullopt;
  }
}

void EnergyModel::set_shape_term(double ec, EnergyTerms& terms) const {
  terms.Ec = ec;
  total(terms);
}

void EnergyModel::add_shape_term(const VisibilityRaster rasters[2], EnergyTerms& terms, double give_up_at) const {
  double ec = 0.0;
  for (int st = 0; st < 2; ++st) {
    const std::optional<ShapeDescriptor> covered = describe_covered(rasters[st]);
    try {
      ec += covered ? shape_context_cost(*covered, outlines_[st]) : 1.0;
    } catch (const Error&) {
      ec += 1.0;
    }
    set_shape_term(ec, terms);
    if (terms.objective >= give_up_at) return;
  }
}

bool EnergyModel::give_up(EnergyTerms& terms, double give_up_at) {
  if (terms.objective < give_up_at) return false;
  terms.complete = false;
  return true;
}

EnergyTerms EnergyModel::evaluate(const Mechanism& m, double give_up_at) const {
  EnergyTerms terms;
  FlatLayout layouts[2];
  double cell_area = 0.0;
  if (!flat_layouts(m, layouts, cell_area, terms)) return terms;
  const VisibilityRaster rasters[2] = {visibility(layouts[0], options_.raster_mm, bounds_),
                                       visibility(layouts[1], options_.raster_mm, bounds_)};
  AreaCounts counts = area_counts(m, layouts, rasters, masks_);
  if (options_.objective == Objective::Seen)
    for (int st = 0; st < 2; ++st) counts.refined_redundant[st] = refined_redundant_cells(m, layouts, rasters, masks_, st);
  add_area_terms(counts, cell_area, terms);
  if (give_up(terms, give_up_at)) return terms;
  // Seen leaves the shape context out (energy.h): it is most of the cost.
  if (options_.objective == Objective::Published) add_shape_term(rasters, terms, give_up_at);
  if (give_up(terms, give_up_at)) return terms;
  terms.collision_free = true;
  if (options_.check_collisions) {
    terms.collision_free = find_collisions(m, options_.collision).collision_free;
    if (!terms.collision_free) {
      terms.E += kCollisionPenalty;
      terms.objective += kCollisionPenalty;
    }
  }
  return terms;
}

}  // namespace popup
