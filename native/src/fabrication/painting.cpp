#include "popup/painting.h"

#include <algorithm>
#include <cmath>

#include "popup/error.h"
#include "popup/flat_state.h"
#include "popup/motion.h"

namespace popup {

Vec2 FaceTexture::uv(const Vec2& p) const {
  const double w = image.cols * mm_per_px, h = image.rows * mm_per_px;
  return {(p.x() - origin_mm.x()) / w, 1.0 - (origin_mm.y() - p.y()) / h};
}

Eigen::Vector4d FaceTexture::colour_at(const Vec2& p) const {
  const int col = std::clamp(static_cast<int>((p.x() - origin_mm.x()) / mm_per_px), 0, image.cols - 1);
  const int row = std::clamp(static_cast<int>((origin_mm.y() - p.y()) / mm_per_px), 0, image.rows - 1);
  const cv::Vec4b c = image.at<cv::Vec4b>(row, col);
  return Eigen::Vector4d(c[2], c[1], c[0], c[3]) / 255.0;
}

namespace {

// The mean colour of a pattern's shape, sampled on a grid over its picture.
Eigen::Vector4d mean_colour(const Pattern& pattern) {
  const Eigen::Vector4d b = pattern.bounds_mm();
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  int n = 0;
  for (int i = 0; i < 64; ++i)
    for (int j = 0; j < 64; ++j) {
      const Vec2 p(b[0] + (i + 0.5) / 64 * (b[2] - b[0]), b[1] + (j + 0.5) / 64 * (b[3] - b[1]));
      if (!pattern.inside(p)) continue;
      sum += pattern.colour_at(p);
      ++n;
    }
  return n ? Eigen::Vector4d(sum / n) : Eigen::Vector4d(1, 1, 1, 1);
}

int raster_at(const VisibilityRaster& r, const Vec2& p) {
  const long k = r.index_at(p);
  return k < 0 ? -1 : r.patch[static_cast<size_t>(k)];
}

cv::Vec4b bgra(const Eigen::Vector4d& rgba) {
  auto byte = [](double v) { return static_cast<unsigned char>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); };
  return {byte(rgba[2]), byte(rgba[1]), byte(rgba[0]), 255};
}

}  // namespace

const char* to_string(RedundantPaint paint) { return paint == RedundantPaint::Page ? "page" : "average"; }

RedundantPaint redundant_paint_from_string(const std::string& name) {
  if (name == "average") return RedundantPaint::Average;
  if (name == "page") return RedundantPaint::Page;
  throw Error("unknown redundant paint '" + name + "' (expected average or page)");
}

std::vector<FaceTexture> paint_faces(const Mechanism& m, const Pattern& source, const Pattern& target,
                                     const PaintOptions& options) {
  if (!(options.dpi > 0 && options.dpi <= 1200)) throw Error("texture resolution must be 1 to 1200 dpi");
  if (!(options.visibility_mm > 0)) throw Error("visibility raster resolution must be positive");
  const double mm_per_px = 25.4 / options.dpi;
  const FlatLayout layouts[2] = {flat_layout(m, FlatState::Untransformed), flat_layout(m, FlatState::Transformed)};
  const VisibilityRaster views[2] = {visibility(layouts[0], options.visibility_mm),
                                     visibility(layouts[1], options.visibility_mm)};
  const std::vector<Pose> end = body_poses(m, 1.0);
  const Eigen::Vector4d average = options.redundant == RedundantPaint::Page
                                      ? page_colour()
                                      : Eigen::Vector4d(0.5 * (mean_colour(source) + mean_colour(target)));

  std::vector<FaceTexture> faces;
  for (const Patch& patch : m.patches) {
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const Vec2& v : patch.polygon) x0 = std::min(x0, v.x()), y0 = std::min(y0, v.y()), x1 = std::max(x1, v.x()), y1 = std::max(y1, v.y());
    const int width = std::max(1, static_cast<int>(std::ceil((x1 - x0) / mm_per_px)));
    const int height = std::max(1, static_cast<int>(std::ceil((y1 - y0) / mm_per_px)));
    if (static_cast<double>(width) * height > 1e8)
      throw Error("patch " + std::to_string(patch.id) + " would need a texture over 100 megapixels: lower the dpi");
    for (int face : {1, -1}) {
      FaceTexture tex;
      tex.patch = patch.id;
      tex.face = face;
      tex.origin_mm = Vec2(x0, y1);
      tex.mm_per_px = mm_per_px;
      tex.image = cv::Mat(height, width, CV_8UC4, cv::Scalar(0, 0, 0, 0));
      // Where each state shows this face, per texture pixel.
      cv::Mat shown(height, width, CV_8UC1, cv::Scalar(0));
      const Pose& to_end = end[patch.body];
      for (int row = 0; row < height; ++row)
        for (int col = 0; col < width; ++col) {
          const Vec2 p(x0 + (col + 0.5) * mm_per_px, y1 - (row + 0.5) * mm_per_px);
          if (!contains(patch.polygon, p)) continue;
          const Vec3 q3 = to_end * lift(p);
          const bool first = layouts[0].face[patch.id] == face && raster_at(views[0], p) == patch.id;
          const bool last = layouts[1].face[patch.id] == face && raster_at(views[1], Vec2(q3.x(), q3.y())) == patch.id;
          shown.at<unsigned char>(row, col) = static_cast<unsigned char>(1 | (first ? 2 : 0) | (last ? 4 : 0));
          tex.seen_untransformed = tex.seen_untransformed || first;
          tex.seen_transformed = tex.seen_transformed || last;
        }
      for (int row = 0; row < height; ++row)
        for (int col = 0; col < width; ++col) {
          const unsigned char s = shown.at<unsigned char>(row, col);
          if (!s) continue;
          const Vec2 p(x0 + (col + 0.5) * mm_per_px, y1 - (row + 0.5) * mm_per_px);
          bool use_target;
          if (tex.seen_untransformed && tex.seen_transformed)
            use_target = (s & 4) && !(s & 2);
          else
            use_target = tex.seen_transformed;
          const Vec3 q3 = to_end * lift(p);
          const Vec2 q = use_target ? Vec2(q3.x(), q3.y()) : p;
          const Pattern& picture = use_target ? target : source;
          tex.image.at<cv::Vec4b>(row, col) = bgra(picture.inside(q) ? picture.colour_at(q) : average);
        }
      faces.push_back(std::move(tex));
    }
  }
  return faces;
}

FaceTexture paint_page(const Mechanism& m, const Pattern& source, const Pattern& target, double width_mm,
                       double height_mm, const PaintOptions& options) {
  if (!(options.dpi > 0 && options.dpi <= 1200)) throw Error("texture resolution must be 1 to 1200 dpi");
  if (!(width_mm > 0 && height_mm > 0)) throw Error("the page needs a positive width and height");
  const double mm_per_px = 25.4 / options.dpi;
  const int width = std::max(1, static_cast<int>(std::ceil(width_mm / mm_per_px)));
  const int height = std::max(1, static_cast<int>(std::ceil(height_mm / mm_per_px)));
  if (static_cast<double>(width) * height > 1e8) throw Error("the page texture would be over 100 megapixels: lower the dpi");
  const VisibilityRaster views[2] = {visibility(flat_layout(m, FlatState::Untransformed), options.visibility_mm),
                                     visibility(flat_layout(m, FlatState::Transformed), options.visibility_mm)};
  FaceTexture page;
  page.patch = -1;
  page.face = 1;
  page.origin_mm = Vec2(-0.5 * width_mm, 0.5 * height_mm);
  page.mm_per_px = mm_per_px;
  page.image = cv::Mat(height, width, CV_8UC4, cv::Scalar(0, 0, 0, 0));
  for (int row = 0; row < height; ++row)
    for (int col = 0; col < width; ++col) {
      const Vec2 p(page.origin_mm.x() + (col + 0.5) * mm_per_px, page.origin_mm.y() - (row + 0.5) * mm_per_px);
      const bool bare_first = raster_at(views[0], p) < 0 && source.inside(p);
      const bool bare_last = raster_at(views[1], p) < 0 && target.inside(p);
      if (!bare_first && !bare_last) continue;
      page.image.at<cv::Vec4b>(row, col) = bgra(bare_first ? source.colour_at(p) : target.colour_at(p));
      page.seen_untransformed = page.seen_untransformed || bare_first;
      page.seen_transformed = page.seen_transformed || bare_last;
    }
  return page;
}

}  // namespace popup
