// Texture painting (paper section 4.4): every face of every patch, front
// and back, gets its own RGBA image, by the face rules:
//   - a face seen in both flat states takes the source picture where only
//     the untransformed state shows it, the target where only the
//     transformed state does, and the source where both or neither do;
//   - a face seen in one state only takes that state's picture whole;
//   - a face seen in neither takes the source picture;
//   - wherever the chosen picture has no shape (a redundant region), the
//     page's own colour, so that paper left standing where no picture is
//     blends into the page, or the average colour of the two patterns, as
//     the paper does (PaintOptions::redundant);
//   - unrepresented regions (a picture's shape that no patch covers) are
//     painted on the page under the pop-up.
// Images live in each patch's own flat frame (the layout at t = 0, seen from
// +z, for both faces), so a back face's image reads mirrored from behind,
// as paper does.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "popup/mechanism.h"
#include "popup/pattern.h"

namespace popup {

enum class RedundantPaint { Average, Page };
const char* to_string(RedundantPaint paint);
RedundantPaint redundant_paint_from_string(const std::string& name);  // throws popup::Error

// The page's colour (book paper, RGBA 0..1), as the add-on shows the page.
inline Eigen::Vector4d page_colour() { return {0.93, 0.91, 0.86, 1.0}; }

struct PaintOptions {
  double dpi = 300.0;        // 300 for print, less for a preview
  // Page by default: from above, the add-on's renders of the ten bench
  // designs (seed 1) differ from the pictures laid on the page by 0.041
  // (mean absolute RGB, 0..1) against 0.055 with the average colour, lower
  // on 19 of the 20 flat states (scripts/redundant_paint_study.py; 0.046
  // against 0.060, and 0.059 against 0.073, on the designs of earlier
  // searches).
  RedundantPaint redundant = RedundantPaint::Page;
  double visibility_mm = 0.25;  // resolution of the visibility rasters behind the rules
};

struct FaceTexture {
  int patch = -1;
  int face = 1;           // +1 front, -1 back
  cv::Mat image;          // 8-bit BGRA, row 0 at the top (largest y)
  Vec2 origin_mm = Vec2::Zero();  // flat-layout position of the image's top-left corner
  double mm_per_px = 1.0;
  // Which pictures the face shows, by the rules above.
  bool seen_untransformed = false, seen_transformed = false;

  // Texture coordinates of a flat-layout point: u right, v up, both 0..1.
  Vec2 uv(const Vec2& flat_mm) const;
  // Colour (RGBA 0..1) at a flat-layout point, nearest pixel.
  Eigen::Vector4d colour_at(const Vec2& flat_mm) const;
};

std::vector<FaceTexture> paint_faces(const Mechanism& mechanism, const Pattern& source, const Pattern& target,
                                     const PaintOptions& options = {});

// The page under the pop-up (patch -1, page coordinates): the unrepresented
// regions, where a picture has shape but no patch covers it, show that
// picture there (the source where both states leave the page bare);
// everywhere else the page is left transparent.
FaceTexture paint_page(const Mechanism& mechanism, const Pattern& source, const Pattern& target, double width_mm,
                       double height_mm, const PaintOptions& options = {});

}  // namespace popup
