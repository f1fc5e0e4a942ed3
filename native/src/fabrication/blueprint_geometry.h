// The plane geometry the blueprint's stages share (joints, pieces, packing,
// assembly): maps of the flat layout onto the sheet, segment and polygon
// predicates, and moving a whole piece. Private to native/src/fabrication/blueprint*.
#pragma once

#include <string>
#include <vector>

#include "popup/blueprint.h"

namespace popup::blueprint_detail {

constexpr double kTolerance = 1e-6;
constexpr double kOverlapMm2 = 0.01;    // pieces touching along an edge share no more than this
constexpr double kCaptionMm = 3.5;      // caption text height
constexpr double kCaptionCharMm = 2.1;  // generous width of one caption character

std::string fmt(double v, int decimals = 1);

Polygon2 mapped(const Affine2& f, const Polygon2& polygon);
Segment mapped(const Affine2& f, const Segment& s);
// The reflection across the line through a and b.
Affine2 reflection(const Vec2& a, const Vec2& b);
Affine2 rotation(double angle);
Affine2 translation(const Vec2& t);
// Flat layout (y up) to sheet (y down), seen from the front: no mirror.
Affine2 flat_to_sheet();

// The side of the line a->b the polygon lies on: +1 left, -1 right, 0 both.
int side_of(const Polygon2& polygon, const Vec2& a, const Vec2& b);
// The part of segment s that lies along edge a-b (collinear), as positions
// t0 < t1 on s; false when none.
bool collinear_overlap(const Segment& s, const Vec2& a, const Vec2& b, double& t0, double& t1,
                       double tolerance = kTolerance);
// Which polygon edge contains the segment, or -1.
int edge_holding(const Polygon2& polygon, const Segment& s);

// The convex hull, counter-clockwise (y up), without collinear points.
Polygon2 convex_hull(std::vector<Vec2> points);

// Everything of a piece that is paper: faces and tabs.
std::vector<Polygon2> paper_of(const Piece& piece);
std::vector<Vec2> points_of(const Piece& piece);
Eigen::AlignedBox2d box_of(const std::vector<Vec2>& points);
// Moves everything drawn on the piece (not its bounds).
void transform(Piece& piece, const Affine2& f);

std::string caption(const Piece& piece);
double caption_width(const Piece& piece);
// Moves the piece's box corner to the origin, with its caption above its
// topmost point, and sets its bounds (the caption's too).
void settle(Piece& piece);

}  // namespace popup::blueprint_detail
