// A pattern: one of the two pictures the pop-up shows. Its shape comes from
// the alpha channel, or from a uniform background colour when the picture
// has no transparency. The shape may have several separate parts (a rose's
// head and its leaf): all are kept, but specks. Both patterns of a design share one page frame (millimetres,
// origin at the page centre, x right, y up).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "popup/page.h"
#include "popup/geometry.h"

namespace popup {

struct PatternOptions {
  // Alpha at or above this counts as inside the shape.
  int alpha_threshold = 128;
  // Without transparency: how far (max over B, G, R, 0..255) a pixel may be
  // from the border colour and still count as background.
  int background_tolerance = 40;
  // Fraction of the border pixels that must be within tolerance of their mean
  // colour for the picture to count as having a uniform background.
  double uniform_border_fraction = 0.95;
  // Outline simplification (Douglas-Peucker), in pixels of the analysed mask.
  double simplify_tolerance_px = 1.0;
  // Pictures larger than this on their longer side are analysed (mask,
  // outline) at this size; the texture keeps the full picture.
  int analysis_max_side_px = 2048;
  // Larger pictures are refused: they would not fit in memory comfortably.
  int max_side_px = 16384;
  // A shape whose largest part is smaller than this many analysed pixels is
  // refused as too small.
  int min_shape_pixels = 64;
  // Separate parts under this fraction of the largest part's area (or under
  // min_shape_pixels) are specks (compression noise, stray strokes): left out.
  double min_part_fraction = 0.002;
};

enum class ShapeSource { Alpha, BackgroundColour };

// One connected part of a shape: its outline and the holes in it.
struct ShapePart {
  Polygon2 outline;
  std::vector<Polygon2> holes;
};

// Where a whole picture (all its pixels) lies on the page.
struct Placement {
  double mm_per_px = 1.0;           // one scale for both patterns
  Vec2 origin_mm = Vec2::Zero();    // page position of the picture's top-left corner
};

struct Pattern {
  std::string path;
  cv::Mat image;  // the full picture, 8-bit BGRA
  // Analysed shape mask, 8-bit, 255 inside: exactly the kept parts with
  // their holes (holes under min_shape_pixels filled), at the analysis size.
  cv::Mat mask;
  double analysis_scale = 1.0;  // mask pixels per picture pixel (<= 1)
  ShapeSource shape_source = ShapeSource::Alpha;
  cv::Vec3b background_bgr{0, 0, 0};  // meaningful for BackgroundColour
  // Outline of the largest part and its holes, in picture pixel
  // coordinates (x right, y down; pixel (i, j) covers [i, i+1) x [j, j+1)),
  // simplified; the vertices lie on the centres of the boundary pixels.
  // Outline counter-clockwise on the page (signed_area(outline_mm()) > 0;
  // negative for the raw pixel coordinates), holes the other way.
  Polygon2 outline_px;
  std::vector<Polygon2> holes_px;
  // The other parts, largest first, in the same coordinates and turns.
  std::vector<ShapePart> other_parts_px;
  int dropped_components = 0;  // specks left out of the shape
  Placement placement;

  int width_px() const { return image.cols; }
  int height_px() const { return image.rows; }
  // Picture pixel coordinates (x right, y down) to page millimetres and back.
  Vec2 to_page(const Vec2& px) const;
  Vec2 to_pixel(const Vec2& page_mm) const;
  // [xmin, ymin, xmax, ymax] of the whole picture on the page.
  Eigen::Vector4d bounds_mm() const;
  Polygon2 outline_mm() const;
  std::vector<Polygon2> holes_mm() const;
  // Every part on the page, the largest first.
  std::vector<ShapePart> parts_mm() const;
  // Area of the shape (outline less holes) in mm^2, from the mask.
  double shape_area_mm2() const;
  // Inside the shape (from the mask) at a page point; false outside the picture.
  bool inside(const Vec2& page_mm) const;
  // Bilinear colour at a page point as straight (not premultiplied) RGBA in
  // 0..1, interpolated premultiplied; (0, 0, 0, 0) outside the picture. With
  // ShapeSource::BackgroundColour the background keeps its colour and alpha.
  Eigen::Vector4d colour_at(const Vec2& page_mm) const;
};

// Loads and analyses a picture. Throws popup::Error saying what is wrong:
// missing file, not an image, too large, no transparency and no uniform
// background, no shape, a shape too small.
Pattern load_pattern(const std::string& path, const PatternOptions& options = {});
// The same for a picture already decoded (any depth and channel count
// imread gives), `name` standing for its path in the messages. An 8-bit BGRA
// picture is not copied: the pattern's image shares its pixels.
Pattern analyse_picture(const cv::Mat& picture, const std::string& name, const PatternOptions& options = {});

// Throws popup::Error unless both sides lie in kMinPageMm..kMaxPageMm.
void check_page_size(double width_mm, double height_mm);

struct PageOptions {
  double width_mm = 210.0;
  double height_mm = 210.0;
  double margin_mm = 10.0;
};

// Places both pictures on one page, each centred and as large as the
// margins allow (pictures of one size share one scale).
void place_on_page(Pattern& source, Pattern& target, const PageOptions& page = {});

}  // namespace popup
