#include "blueprint_geometry.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace popup::blueprint_detail {

std::string fmt(double v, int decimals) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(decimals);
  out << v;
  return out.str();
}

Polygon2 mapped(const Affine2& f, const Polygon2& polygon) {
  Polygon2 out;
  for (const Vec2& v : polygon) out.push_back(f(v));
  return out;
}

Segment mapped(const Affine2& f, const Segment& s) { return {f(s.a), f(s.b)}; }

Affine2 reflection(const Vec2& a, const Vec2& b) {
  const Vec2 d = (b - a).normalized();
  Affine2 r;
  r.linear = 2.0 * d * d.transpose() - Eigen::Matrix2d::Identity();
  r.offset = a - r.linear * a;
  return r;
}

Affine2 rotation(double angle) {
  Affine2 r;
  r.linear << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  return r;
}

Affine2 translation(const Vec2& t) {
  Affine2 r;
  r.offset = t;
  return r;
}

Affine2 flat_to_sheet() {
  Affine2 f;
  f.linear << 1, 0, 0, -1;
  return f;
}

int side_of(const Polygon2& polygon, const Vec2& a, const Vec2& b) {
  const Line2 line{a, (b - a).normalized()};
  bool left = false, right = false;
  for (const Vec2& v : polygon) {
    const double d = line.signed_distance(v);
    left = left || d > kTolerance;
    right = right || d < -kTolerance;
  }
  return left && right ? 0 : left ? 1 : -1;
}

bool collinear_overlap(const Segment& s, const Vec2& a, const Vec2& b, double& t0, double& t1, double tolerance) {
  const double len = s.length();
  if (len < kTolerance) return false;
  const Line2 line{s.a, (s.b - s.a) / len};
  if (std::abs(line.signed_distance(a)) > tolerance || std::abs(line.signed_distance(b)) > tolerance) return false;
  const double pa = line.position(a), pb = line.position(b);
  t0 = std::max(0.0, std::min(pa, pb));
  t1 = std::min(len, std::max(pa, pb));
  return t1 - t0 > kTolerance;
}

int edge_holding(const Polygon2& polygon, const Segment& s) {
  const size_t n = polygon.size();
  for (size_t i = 0; i < n; ++i) {
    double t0 = 0, t1 = 0;
    if (collinear_overlap(s, polygon[i], polygon[(i + 1) % n], t0, t1) && t0 < kTolerance &&
        t1 > s.length() - kTolerance)
      return static_cast<int>(i);
  }
  return -1;
}

Polygon2 convex_hull(std::vector<Vec2> points) {
  std::sort(points.begin(), points.end(), [](const Vec2& a, const Vec2& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (points.size() < 3) return points;
  Polygon2 hull(2 * points.size());
  size_t k = 0;
  for (size_t i = 0; i < points.size(); ++i) {  // the lower chain, then the upper (Andrew's monotone chain)
    while (k >= 2 && cross(hull[k - 1] - hull[k - 2], points[i] - hull[k - 2]) <= 0) --k;
    hull[k++] = points[i];
  }
  for (size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross(hull[k - 1] - hull[k - 2], points[i] - hull[k - 2]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);  // the last point is the first again
  return hull;
}

std::vector<Polygon2> paper_of(const Piece& piece) {
  std::vector<Polygon2> parts;
  for (const PieceFace& f : piece.faces) parts.push_back(f.outline);
  for (const GlueTab& t : piece.tabs) parts.push_back(t.outline);
  return parts;
}

std::vector<Vec2> points_of(const Piece& piece) {
  std::vector<Vec2> points;
  for (const Polygon2& part : paper_of(piece)) points.insert(points.end(), part.begin(), part.end());
  return points;
}

Eigen::AlignedBox2d box_of(const std::vector<Vec2>& points) {
  Eigen::AlignedBox2d box;
  for (const Vec2& v : points) box.extend(v);
  return box;
}

void transform(Piece& piece, const Affine2& f) {
  for (std::vector<PieceFace>* faces : {&piece.faces, &piece.back_side})
    for (PieceFace& face : *faces) {
      face.outline = mapped(f, face.outline);
      face.from_flat = f * face.from_flat;
    }
  for (GlueTab& t : piece.tabs) {
    t.outline = mapped(f, t.outline);
    t.base = mapped(f, t.base);
    t.from_destination = f * t.from_destination;
  }
  for (FoldLine& l : piece.folds) l.line = mapped(f, l.line);
  for (GlueMark& g : piece.marks) g.outline = mapped(f, g.outline);
  for (SlitCut& s : piece.slits) s.line = mapped(f, s.line);
  for (Segment& s : piece.flap_edges) s = mapped(f, s);
  for (Vec2& v : piece.registration) v = f(v);
  for (Polygon2& c : piece.cut) c = mapped(f, c);
  piece.caption_at = f(piece.caption_at);
}

std::string caption(const Piece& piece) { return std::to_string(piece.part) + "  " + piece.name; }
double caption_width(const Piece& piece) { return kCaptionCharMm * static_cast<double>(caption(piece).size()); }

void settle(Piece& piece) {
  Eigen::AlignedBox2d box = box_of(points_of(piece));
  transform(piece, translation(Vec2(-box.min().x(), -box.min().y() + kCaptionMm + 1.5)));
  // Over the piece's topmost point (a turned piece leaves its box's corner
  // empty), inside the box where the caption is not wider than it.
  const std::vector<Vec2> points = points_of(piece);
  const Vec2 top = *std::min_element(points.begin(), points.end(), [](const Vec2& a, const Vec2& b) {
    return a.y() < b.y() - 1e-9 || (a.y() < b.y() + 1e-9 && a.x() < b.x());
  });
  box = box_of(points);
  const double room = std::max(0.0, box.max().x() - caption_width(piece));
  piece.caption_at = Vec2(std::clamp(top.x() - 0.5 * caption_width(piece), 0.0, room), kCaptionMm);
  piece.bounds = Eigen::AlignedBox2d(Vec2::Zero(), Vec2(std::max(box.max().x(), caption_width(piece)), box.max().y()));
}

}  // namespace popup::blueprint_detail
