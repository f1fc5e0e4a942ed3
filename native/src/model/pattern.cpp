// Pattern: loading a picture, finding its shape and outline, and placing the
// two pictures of a design on the page.

#include "popup/pattern.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "popup/error.h"

namespace popup {
namespace {

std::string quoted(const std::string& path) { return "'" + path + "'"; }

std::string mm(double value) {
  std::ostringstream text;
  text << value << " mm";
  return text.str();
}

// Shoelace area of an OpenCV contour in its own coordinates (pixel x right,
// y down): negative for the orientation that shows counter-clockwise on the
// page.
double shoelace(const std::vector<cv::Point>& contour) {
  double twice = 0.0;
  for (std::size_t i = 0, n = contour.size(); i < n; ++i) {
    const cv::Point& a = contour[i];
    const cv::Point& b = contour[(i + 1) % n];
    twice += static_cast<double>(a.x) * b.y - static_cast<double>(b.x) * a.y;
  }
  return 0.5 * twice;
}

// Any picture OpenCV decodes, as 8-bit BGRA. `has_alpha` tells whether the
// file carried an alpha channel.
cv::Mat to_bgra8(const cv::Mat& decoded, const std::string& path, bool& has_alpha) {
  cv::Mat eight_bit;
  switch (decoded.depth()) {
    case CV_8U:
      eight_bit = decoded;
      break;
    case CV_16U:
      decoded.convertTo(eight_bit, CV_8U, 1.0 / 257.0);  // 65535 -> 255
      break;
    default:
      throw Error(quoted(path) +
                  " has a pixel format that is not supported (only 8 and 16 bits per channel)");
  }
  cv::Mat bgra;
  has_alpha = false;
  switch (eight_bit.channels()) {
    case 1:
      cv::cvtColor(eight_bit, bgra, cv::COLOR_GRAY2BGRA);
      break;
    case 2: {  // grey and alpha (OpenCV usually expands these itself)
      std::vector<cv::Mat> planes;
      cv::split(eight_bit, planes);
      cv::merge(std::vector<cv::Mat>{planes[0], planes[0], planes[0], planes[1]}, bgra);
      has_alpha = true;
      break;
    }
    case 3:
      cv::cvtColor(eight_bit, bgra, cv::COLOR_BGR2BGRA);
      break;
    case 4:
      bgra = eight_bit;  // no copy: a picture of 16384^2 pixels is a gigabyte
      has_alpha = true;
      break;
    default:
      throw Error(quoted(path) + " has " + std::to_string(eight_bit.channels()) +
                  " colour channels; only grey, colour and colour with alpha are supported");
  }
  return bgra;
}

// The colour of a uniform picture border, if there is one: at least
// `fraction` of the border pixels within `tolerance` of the border's mean
// colour. The colour returned is the mean of those pixels (so the few that
// are not background do not pull it).
bool uniform_border_colour(const cv::Mat& bgra, int tolerance, double fraction,
                           cv::Vec3b& colour) {
  const int w = bgra.cols, h = bgra.rows;
  std::vector<cv::Vec3d> border;
  border.reserve(2 * static_cast<std::size_t>(w + h));
  auto take = [&](int x, int y) {
    const cv::Vec4b& p = bgra.at<cv::Vec4b>(y, x);
    border.emplace_back(p[0], p[1], p[2]);
  };
  for (int x = 0; x < w; ++x) {
    take(x, 0);
    if (h > 1) take(x, h - 1);
  }
  for (int y = 1; y < h - 1; ++y) {
    take(0, y);
    if (w > 1) take(w - 1, y);
  }

  cv::Vec3d mean(0, 0, 0);
  for (const cv::Vec3d& p : border) mean += p;
  mean /= static_cast<double>(border.size());

  auto near = [&](const cv::Vec3d& p) {
    for (int c = 0; c < 3; ++c)
      if (std::abs(p[c] - mean[c]) > tolerance) return false;
    return true;
  };
  cv::Vec3d inlier_sum(0, 0, 0);
  std::size_t inliers = 0;
  for (const cv::Vec3d& p : border) {
    if (near(p)) {
      inlier_sum += p;
      ++inliers;
    }
  }
  if (inliers == 0 || static_cast<double>(inliers) < fraction * static_cast<double>(border.size()))
    return false;
  for (int c = 0; c < 3; ++c)
    colour[c] = cv::saturate_cast<uchar>(inlier_sum[c] / static_cast<double>(inliers));
  return true;
}

// The shape mask (255 inside) of a BGRA picture.
cv::Mat shape_mask(const cv::Mat& bgra, ShapeSource source, const cv::Vec3b& background,
                   const PatternOptions& options) {
  cv::Mat mask;
  if (source == ShapeSource::Alpha) {
    cv::Mat alpha;
    cv::extractChannel(bgra, alpha, 3);
    cv::compare(alpha, options.alpha_threshold, mask, cv::CMP_GE);
  } else {
    // Largest difference over the channels; alpha is opaque here, so its
    // difference is 0 and does not count.
    cv::Mat diff;
    cv::absdiff(bgra, cv::Scalar(background[0], background[1], background[2], 255), diff);
    cv::Mat largest;
    cv::reduce(diff.reshape(1, static_cast<int>(diff.total())), largest, 1, cv::REDUCE_MAX);
    cv::compare(largest.reshape(1, bgra.rows), options.background_tolerance, mask, cv::CMP_GT);
  }
  return mask;
}

// Keeps the 8-connected parts of `mask` that are not specks (under
// `min_pixels` or `min_fraction` of the largest part) and fills holes smaller
// than `min_pixels`; returns how many specks were left out, and the largest
// part's pixel count in `largest`.
int drop_specks(cv::Mat& mask, int min_pixels, double min_fraction, int& largest) {
  cv::Mat labels, stats, centroids;
  const int count = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  largest = 0;
  for (int i = 1; i < count; ++i) largest = std::max(largest, stats.at<int>(i, cv::CC_STAT_AREA));
  const double least = std::max(static_cast<double>(min_pixels), min_fraction * largest);
  std::vector<uchar> keep(static_cast<std::size_t>(count), 0);
  int dropped = 0;
  for (int i = 1; i < count; ++i) {
    // The largest part always stays: a shape too small is refused below.
    keep[static_cast<std::size_t>(i)] = stats.at<int>(i, cv::CC_STAT_AREA) >= least ||
                                        stats.at<int>(i, cv::CC_STAT_AREA) == largest;
    dropped += !keep[static_cast<std::size_t>(i)];
  }
  for (int y = 0; y < mask.rows; ++y) {
    const int* label = labels.ptr<int>(y);
    uchar* m = mask.ptr<uchar>(y);
    for (int x = 0; x < mask.cols; ++x) m[x] = keep[static_cast<std::size_t>(label[x])] ? 255 : 0;
  }

  // Holes are the 4-connected background regions that do not reach the
  // picture border (they are what findContours reports as holes of an
  // 8-connected component).
  cv::Mat background = ~mask;
  const int regions =
      cv::connectedComponentsWithStats(background, labels, stats, centroids, 4, CV_32S);
  std::vector<uchar> fill(static_cast<std::size_t>(regions), 0);
  bool any = false;
  for (int i = 1; i < regions; ++i) {
    const int x = stats.at<int>(i, cv::CC_STAT_LEFT), y = stats.at<int>(i, cv::CC_STAT_TOP);
    const int w = stats.at<int>(i, cv::CC_STAT_WIDTH), h = stats.at<int>(i, cv::CC_STAT_HEIGHT);
    const bool reaches_border = x == 0 || y == 0 || x + w == mask.cols || y + h == mask.rows;
    if (!reaches_border && stats.at<int>(i, cv::CC_STAT_AREA) < min_pixels) {
      fill[static_cast<std::size_t>(i)] = 1;
      any = true;
    }
  }
  if (any) {
    for (int y = 0; y < mask.rows; ++y) {
      const int* label = labels.ptr<int>(y);
      uchar* m = mask.ptr<uchar>(y);
      for (int x = 0; x < mask.cols; ++x)
        if (fill[static_cast<std::size_t>(label[x])]) m[x] = 255;
    }
  }
  return dropped;
}

// Douglas-Peucker, falling back to the full contour when simplifying would
// collapse a thin region to fewer than 3 vertices or no area.
std::vector<cv::Point> simplify(const std::vector<cv::Point>& contour, double tolerance) {
  if (tolerance <= 0.0) return contour;
  std::vector<cv::Point> simplified;
  cv::approxPolyDP(contour, simplified, tolerance, true);
  if (simplified.size() < 3 || shoelace(simplified) == 0.0) return contour;
  return simplified;
}

// Mask pixel (x, y) is the square [x, x+1) x [y, y+1); findContours returns
// the centres of the boundary pixels, here in full picture pixels.
Polygon2 to_picture_pixels(const std::vector<cv::Point>& contour, double scale) {
  Polygon2 polygon;
  polygon.reserve(contour.size());
  for (const cv::Point& p : contour) polygon.emplace_back((p.x + 0.5) / scale, (p.y + 0.5) / scale);
  return polygon;
}

void check_options(const PatternOptions& o) {
  if (o.alpha_threshold < 0 || o.alpha_threshold > 255)
    throw Error("alpha threshold must be between 0 and 255 (got " +
                std::to_string(o.alpha_threshold) + ")");
  if (o.background_tolerance < 0 || o.background_tolerance > 255)
    throw Error("background tolerance must be between 0 and 255 (got " +
                std::to_string(o.background_tolerance) + ")");
  if (o.analysis_max_side_px < 1 || o.max_side_px < 1)
    throw Error("picture size limits must be positive");
}

}  // namespace

Pattern analyse_picture(const cv::Mat& decoded, const std::string& path, const PatternOptions& options) {
  check_options(options);
  if (decoded.empty()) throw Error(quoted(path) + " is an empty picture");
  if (std::max(decoded.cols, decoded.rows) > options.max_side_px) {
    std::ostringstream message;
    message << quoted(path) << " is " << decoded.cols << " x " << decoded.rows
            << " pixels; the longer side may be at most " << options.max_side_px
            << " pixels: scale it down";
    throw Error(message.str());
  }

  if (static_cast<long long>(decoded.cols) * decoded.rows < options.min_shape_pixels)
    throw Error(quoted(path) + " is " + std::to_string(decoded.cols) + " x " + std::to_string(decoded.rows) +
                " pixels: too small for a shape (at least " + std::to_string(options.min_shape_pixels) +
                " pixels are needed)");

  Pattern pattern;
  pattern.path = path;
  bool has_alpha = false;
  pattern.image = to_bgra8(decoded, path, has_alpha);

  // Where the shape comes from: transparency, or else a uniform background.
  double min_alpha = 255.0;
  if (has_alpha) {
    cv::Mat alpha;
    cv::extractChannel(pattern.image, alpha, 3);
    cv::minMaxLoc(alpha, &min_alpha);
  }
  if (min_alpha < 255.0) {
    pattern.shape_source = ShapeSource::Alpha;
  } else if (uniform_border_colour(pattern.image, options.background_tolerance,
                                   options.uniform_border_fraction, pattern.background_bgr)) {
    pattern.shape_source = ShapeSource::BackgroundColour;
  } else {
    throw Error(quoted(path) +
                " has no transparency and no uniform background colour: save it as a PNG with "
                "an alpha channel");
  }

  // Analyse large pictures at a reduced size; the texture keeps every pixel.
  const int longer = std::max(pattern.width_px(), pattern.height_px());
  cv::Mat analysed = pattern.image;
  if (longer > options.analysis_max_side_px) {
    pattern.analysis_scale = static_cast<double>(options.analysis_max_side_px) / longer;
    const cv::Size size(
        std::max(1, static_cast<int>(std::lround(pattern.width_px() * pattern.analysis_scale))),
        std::max(1, static_cast<int>(std::lround(pattern.height_px() * pattern.analysis_scale))));
    cv::resize(pattern.image, analysed, size, 0, 0, cv::INTER_AREA);
  }
  pattern.mask = shape_mask(analysed, pattern.shape_source, pattern.background_bgr, options);

  if (cv::countNonZero(pattern.mask) == 0) {
    // A shape can vanish only by the reduction: then it is too small, not absent.
    const bool absent = pattern.analysis_scale == 1.0 ||
                        cv::countNonZero(shape_mask(pattern.image, pattern.shape_source,
                                                    pattern.background_bgr, options)) == 0;
    if (absent && pattern.shape_source == ShapeSource::Alpha)
      throw Error(quoted(path) + " has no shape: every pixel is transparent");
    if (absent)
      throw Error(quoted(path) + " has no shape: it has no transparency and every pixel is the colour of its border; "
                                 "save the shape on a transparent or contrasting background");
  }
  int area = 0;
  if (cv::countNonZero(pattern.mask) > 0)
    pattern.dropped_components = drop_specks(pattern.mask, options.min_shape_pixels, options.min_part_fraction, area);
  if (area == 0 || area < options.min_shape_pixels)
    throw Error(quoted(path) + ": the shape is too small (" + std::to_string(area) +
                " pixels; at least " + std::to_string(options.min_shape_pixels) + " needed)");

  // Contours of the kept parts. The zero frame lets a shape that touches
  // the picture border still get a closed outline along it.
  cv::Mat framed;
  cv::copyMakeBorder(pattern.mask, framed, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> hierarchy;
  cv::findContours(framed, contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_SIMPLE,
                   cv::Point(-1, -1));
  // Outer boundaries, largest first (an island in a hole is one too).
  std::vector<int> outers;
  for (int i = 0; i < static_cast<int>(contours.size()); ++i)
    if (hierarchy[i][3] == -1) outers.push_back(i);
  std::stable_sort(outers.begin(), outers.end(), [&](int a, int b) {
    return std::abs(shoelace(contours[a])) > std::abs(shoelace(contours[b]));
  });
  for (int outer : outers) {
    std::vector<cv::Point> outline = simplify(contours[outer], options.simplify_tolerance_px);
    if (shoelace(outline) == 0.0) {
      if (outer == outers.front())
        throw Error(quoted(path) + ": the shape is too thin to have an outline (lines one pixel wide)");
      continue;  // a hair-thin part: it stays in the mask only
    }
    if (shoelace(outline) > 0.0) std::reverse(outline.begin(), outline.end());
    ShapePart part;
    part.outline = to_picture_pixels(outline, pattern.analysis_scale);
    for (int i = hierarchy[outer][2]; i >= 0; i = hierarchy[i][0]) {
      std::vector<cv::Point> hole = simplify(contours[i], options.simplify_tolerance_px);
      if (shoelace(hole) < 0.0) std::reverse(hole.begin(), hole.end());
      part.holes.push_back(to_picture_pixels(hole, pattern.analysis_scale));
    }
    if (outer == outers.front()) {
      pattern.outline_px = std::move(part.outline);
      pattern.holes_px = std::move(part.holes);
    } else {
      pattern.other_parts_px.push_back(std::move(part));
    }
  }
  return pattern;
}

Vec2 Pattern::to_page(const Vec2& px) const {
  return placement.origin_mm + placement.mm_per_px * Vec2(px.x(), -px.y());
}

Vec2 Pattern::to_pixel(const Vec2& page_mm) const {
  const Vec2 d = (page_mm - placement.origin_mm) / placement.mm_per_px;
  return {d.x(), -d.y()};
}

Eigen::Vector4d Pattern::bounds_mm() const {
  const Vec2 top_left = to_page(Vec2(0.0, 0.0));
  const Vec2 bottom_right = to_page(Vec2(width_px(), height_px()));
  return {top_left.x(), bottom_right.y(), bottom_right.x(), top_left.y()};
}

Polygon2 Pattern::outline_mm() const {
  Polygon2 polygon;
  polygon.reserve(outline_px.size());
  for (const Vec2& p : outline_px) polygon.push_back(to_page(p));
  return polygon;
}

std::vector<Polygon2> Pattern::holes_mm() const {
  std::vector<Polygon2> holes;
  holes.reserve(holes_px.size());
  for (const Polygon2& hole : holes_px) {
    Polygon2& mapped = holes.emplace_back();
    mapped.reserve(hole.size());
    for (const Vec2& p : hole) mapped.push_back(to_page(p));
  }
  return holes;
}

std::vector<ShapePart> Pattern::parts_mm() const {
  auto on_page = [&](const Polygon2& polygon) {
    Polygon2 out;
    out.reserve(polygon.size());
    for (const Vec2& p : polygon) out.push_back(to_page(p));
    return out;
  };
  std::vector<ShapePart> parts{ShapePart{outline_mm(), holes_mm()}};
  for (const ShapePart& part_px : other_parts_px) {
    ShapePart& part = parts.emplace_back();
    part.outline = on_page(part_px.outline);
    for (const Polygon2& hole : part_px.holes) part.holes.push_back(on_page(hole));
  }
  return parts;
}

double Pattern::shape_area_mm2() const {
  if (mask.empty()) return 0.0;
  const double mm_per_mask_px = placement.mm_per_px / analysis_scale;
  return cv::countNonZero(mask) * mm_per_mask_px * mm_per_mask_px;
}

bool Pattern::inside(const Vec2& page_mm) const {
  if (mask.empty()) return false;
  const Vec2 px = to_pixel(page_mm);
  if (!(px.x() >= 0.0 && px.y() >= 0.0 && px.x() < width_px() && px.y() < height_px()))
    return false;
  // Nearest mask pixel; the clamp absorbs the rounding of the reduced size.
  const int x = std::clamp(static_cast<int>(px.x() * analysis_scale), 0, mask.cols - 1);
  const int y = std::clamp(static_cast<int>(px.y() * analysis_scale), 0, mask.rows - 1);
  return mask.at<uchar>(y, x) != 0;
}

Eigen::Vector4d Pattern::colour_at(const Vec2& page_mm) const {
  const Eigen::Vector4d transparent = Eigen::Vector4d::Zero();
  if (image.empty()) return transparent;
  const Vec2 px = to_pixel(page_mm);
  if (!(px.x() >= 0.0 && px.y() >= 0.0 && px.x() < width_px() && px.y() < height_px()))
    return transparent;

  // Pixel centres sit at integer + 0.5; neighbours past the edge repeat it.
  const double u = px.x() - 0.5, v = px.y() - 0.5;
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  const double fx = u - x0, fy = v - y0;
  // Interpolate premultiplied colour, so that the (arbitrary) colour of
  // transparent pixels does not bleed into the shape's edge.
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();  // premultiplied R, G, B and A
  for (int dy = 0; dy < 2; ++dy) {
    for (int dx = 0; dx < 2; ++dx) {
      const double weight = (dx ? fx : 1.0 - fx) * (dy ? fy : 1.0 - fy);
      if (weight == 0.0) continue;
      const int x = std::clamp(x0 + dx, 0, width_px() - 1);
      const int y = std::clamp(y0 + dy, 0, height_px() - 1);
      const cv::Vec4b& p = image.at<cv::Vec4b>(y, x);
      const double alpha = p[3] / 255.0;
      sum += weight * Eigen::Vector4d(p[2] / 255.0 * alpha, p[1] / 255.0 * alpha,
                                      p[0] / 255.0 * alpha, alpha);
    }
  }
  if (sum[3] <= 0.0) return transparent;
  return {sum[0] / sum[3], sum[1] / sum[3], sum[2] / sum[3], sum[3]};
}

void check_page_size(double width_mm, double height_mm) {
  // Within a book's sizes: a larger page makes the energy's rasters (and the
  // time before the search) grow without bound, a smaller one fits no mechanism.
  if (!(width_mm >= kMinPageMm && width_mm <= kMaxPageMm && height_mm >= kMinPageMm && height_mm <= kMaxPageMm)) {
    std::ostringstream message;
    message << "the page must be " << kMinPageMm << " to " << kMaxPageMm << " mm on each side, not " << width_mm
            << " x " << mm(height_mm);
    throw Error(message.str());
  }
}

void place_on_page(Pattern& source, Pattern& target, const PageOptions& page) {
  std::ostringstream size;
  size << page.width_mm << " x " << mm(page.height_mm);
  check_page_size(page.width_mm, page.height_mm);
  if (!(page.margin_mm >= 0.0) || !std::isfinite(page.margin_mm))
    throw Error("the page margin must not be negative (got " + mm(page.margin_mm) + ")");
  const double room_x = page.width_mm - 2.0 * page.margin_mm;
  const double room_y = page.height_mm - 2.0 * page.margin_mm;
  if (!(room_x > 0.0 && room_y > 0.0))
    throw Error("a margin of " + mm(page.margin_mm) + " leaves no room on a " +
                size.str() + " page");
  for (const Pattern* pattern : {&source, &target})
    if (pattern->image.empty())
      throw Error("cannot place a pattern without a picture on the page");

  // Each picture as large as the margins allow: pictures of one size share
  // a scale (drawn on one canvas, their shapes keep their sizes); between
  // sizes a pixel is no common unit, and one scale for both made a 512-pixel
  // robot beside a 12000-pixel car a speck of 8 mm.
  for (Pattern* pattern : {&source, &target}) {
    const double mm_per_px = std::min(room_x / pattern->width_px(), room_y / pattern->height_px());
    pattern->placement.mm_per_px = mm_per_px;
    // Centred: the top-left corner is half the picture left of and above the
    // origin. The fast search may move the target picture from here a
    // little (SolveOptions::target_shift_mm).
    pattern->placement.origin_mm =
        Vec2(-0.5 * mm_per_px * pattern->width_px(), 0.5 * mm_per_px * pattern->height_px());
  }
}

}  // namespace popup
