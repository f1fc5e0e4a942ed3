// Shape context: sampling, descriptors and the matching cost, on shapes
// drawn here; and one check of our ordering against OpenCV's.
#include "popup/shape_context.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <thread>

#include "popup/error.h"
#include "support.h"

#include <opencv2/shape.hpp>

namespace popup {
namespace {

Polygon2 ellipse(double rx, double ry, int vertices = 64, Vec2 centre = Vec2::Zero()) {
  Polygon2 p;
  for (int i = 0; i < vertices; ++i) {
    const double t = 2.0 * kPi * i / vertices;
    p.push_back(centre + Vec2(rx * std::cos(t), ry * std::sin(t)));
  }
  return p;
}
Polygon2 disk() { return ellipse(1.0, 1.0); }
Polygon2 triangle() { return {{-1.0, -0.57735}, {1.0, -0.57735}, {0.0, 1.1547}}; }
Polygon2 square() { return {{0.0, 0.0}, {1.0, 0.0}, {1.0, 1.0}, {0.0, 1.0}}; }
Polygon2 rectangle(double w, double h) { return {{0.0, 0.0}, {w, 0.0}, {w, h}, {0.0, h}}; }
// Asymmetric, non-convex.
Polygon2 l_shape() { return {{0.0, 0.0}, {2.0, 0.0}, {2.0, 0.7}, {0.8, 0.7}, {0.8, 2.2}, {0.0, 2.2}}; }
Polygon2 star() {
  Polygon2 p;
  for (int i = 0; i < 10; ++i) {
    const double t = kPi * i / 5.0 + 0.3, r = i % 2 ? 0.45 : 1.0;
    p.push_back({r * std::cos(t), r * std::sin(t)});
  }
  return p;
}

Polygon2 transformed(const Polygon2& p, double scale, const Vec2& offset) {
  Polygon2 q;
  for (const Vec2& v : p) q.push_back(scale * v + offset);
  return q;
}
Polygon2 rotated_about_origin(const Polygon2& p, double angle) {
  const Eigen::Rotation2Dd rotation(angle);
  Polygon2 q;
  for (const Vec2& v : p) q.push_back(rotation * v);
  return q;
}

using testing::error_message;

TEST(ShapeContext, SampleContourSpreadsExactlyNPointsEvenly) {
  const std::vector<Vec2> points = sample_contour(square(), 100);
  ASSERT_EQ(points.size(), 100u);
  const double spacing = 4.0 / 100;
  for (size_t i = 0; i < points.size(); ++i) {
    const double gap = (points[(i + 1) % points.size()] - points[i]).norm();
    EXPECT_NEAR(gap, spacing, 0.01 * spacing) << "between samples " << i << " and " << i + 1;
  }
  // Starts at the lower-left corner and runs counter-clockwise.
  EXPECT_NEAR((points[0] - Vec2(0.0, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((points[25] - Vec2(1.0, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_GT(points[1].x(), points[0].x());

  // Where samples cut corners the arc length between them is still even.
  const std::vector<Vec2> seven = sample_contour(rectangle(2.0, 1.0), 7);
  ASSERT_EQ(seven.size(), 7u);
  auto arc_length = [](const Vec2& p) {  // along the 2 x 1 rectangle from (0, 0)
    if (p.y() < 1e-12) return p.x();
    if (p.x() > 2.0 - 1e-12) return 2.0 + p.y();
    if (p.y() > 1.0 - 1e-12) return 3.0 + (2.0 - p.x());
    return 5.0 + (1.0 - p.y());
  };
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(arc_length(seven[i]), i * 6.0 / 7.0, 1e-9) << i;
}

TEST(ShapeContext, SamplesDoNotDependOnTheVertexListsStartOrOrientation) {
  for (const Polygon2& shape : {l_shape(), star(), triangle(), disk()}) {
    const std::vector<Vec2> reference = sample_contour(shape, 100);
    Polygon2 clockwise(shape.rbegin(), shape.rend());
    Polygon2 shifted = shape;
    std::rotate(shifted.begin(), shifted.begin() + 2, shifted.end());
    Polygon2 shifted_clockwise(shifted.rbegin(), shifted.rend());
    for (const Polygon2& variant : {clockwise, shifted, shifted_clockwise}) {
      const std::vector<Vec2> points = sample_contour(variant, 100);
      ASSERT_EQ(points.size(), reference.size());
      for (size_t i = 0; i < points.size(); ++i) EXPECT_NEAR((points[i] - reference[i]).norm(), 0.0, 1e-12) << i;
    }
    const double cost = shape_context_cost(shape, disk());
    EXPECT_NEAR(shape_context_cost(clockwise, disk()), cost, 1e-6);
    EXPECT_NEAR(shape_context_cost(shifted, disk()), cost, 1e-6);
    EXPECT_NEAR(shape_context_cost(disk(), shifted_clockwise), cost, 1e-6);
  }
}

TEST(ShapeContext, DescriptorRowsAreNormalisedHistograms) {
  const ShapeContextOptions options;
  const ShapeDescriptor d = describe_shape(l_shape(), options);
  const int bins = options.radial_bins * options.angular_bins;
  ASSERT_EQ(d.points.size(), 100u);
  ASSERT_EQ(d.histograms.rows(), 100);
  ASSERT_EQ(d.histograms.cols(), bins);
  EXPECT_GE(d.histograms.minCoeff(), 0.0f);
  ASSERT_EQ(d.nonzero_begin.size(), 101u);
  for (int i = 0; i < 100; ++i) {
    EXPECT_NEAR(d.histograms.row(i).sum(), 1.0f, 1e-5f) << i;
    EXPECT_NEAR(d.row_sums(i), 1.0f, 1e-5f) << i;
    const int nonzero = d.nonzero_begin[i + 1] - d.nonzero_begin[i];
    EXPECT_EQ(nonzero, (d.histograms.row(i).array() > 0.0f).count()) << i;
  }
  // The scale unit is the mean pairwise distance.
  const ShapeDescriptor big = describe_shape(transformed(l_shape(), 3.0, {5.0, -2.0}), options);
  EXPECT_NEAR(big.mean_distance, 3.0 * d.mean_distance, 1e-9);
}

TEST(ShapeContext, IdenticalShapesCostExactlyZero) {
  for (const Polygon2& shape : {disk(), triangle(), square(), l_shape(), star()}) {
    EXPECT_EQ(shape_context_cost(shape, shape), 0.0);
    const ShapeDescriptor d = describe_shape(shape);
    EXPECT_EQ(shape_context_cost(d, d), 0.0);
  }
  ShapeContextOptions hard;
  hard.soft_bins = false;
  EXPECT_EQ(shape_context_cost(star(), star(), hard), 0.0);
}

TEST(ShapeContext, TranslatedAndScaledCopiesCostNearlyZero) {
  for (const Polygon2& shape : {disk(), triangle(), l_shape(), star(), ellipse(1.0, 1.6, 37)}) {
    EXPECT_LT(shape_context_cost(shape, transformed(shape, 1.0, {123.4, -56.7})), 1e-6);
    EXPECT_LT(shape_context_cost(shape, transformed(shape, 0.037, {0.3, 0.1})), 1e-6);
    EXPECT_LT(shape_context_cost(transformed(shape, 5.3, {-1e3, 2e3}), shape), 1e-6);
  }
}

TEST(ShapeContext, IsNotRotationInvariant) {
  // The patterns are upright: a triangle on its tip is a different shape.
  const double upside_down = shape_context_cost(triangle(), rotated_about_origin(triangle(), kPi));
  EXPECT_GT(upside_down, 0.05);
  // A rotation by a whole turn changes nothing.
  EXPECT_LT(shape_context_cost(l_shape(), rotated_about_origin(l_shape(), 2.0 * kPi)), 1e-6);
}

TEST(ShapeContext, CostsOrderShapesPlausibly) {
  const double disk_ellipse = shape_context_cost(disk(), ellipse(1.0, 1.1));
  const double disk_triangle = shape_context_cost(disk(), triangle());
  const double square_disk = shape_context_cost(square(), disk());
  const double square_triangle = shape_context_cost(square(), triangle());
  // Measured: disk-ellipse 0.0072, square-disk 0.092, square-triangle 0.204,
  // disk-triangle 0.2195 (OpenCV gives disk-triangle 0.20 on these samples).
  EXPECT_GT(disk_ellipse, 1e-4);
  EXPECT_GT(disk_triangle, disk_ellipse * 5.0);
  EXPECT_GT(square_disk, 0.05);
  EXPECT_GT(disk_triangle, 0.1);
  EXPECT_LT(square_disk, disk_triangle);  // a square is rounder than a triangle
  EXPECT_LT(square_disk, square_triangle);
  for (double cost : {disk_ellipse, disk_triangle, square_disk, square_triangle}) EXPECT_LE(cost, 1.0);
  // Growing the ellipse's eccentricity grows the cost.
  double previous = 0.0;
  for (double ry : {1.05, 1.2, 1.5, 2.0, 3.0}) {
    const double cost = shape_context_cost(disk(), ellipse(1.0, ry));
    EXPECT_GT(cost, previous) << ry;
    previous = cost;
  }
}

TEST(ShapeContext, CostIsSymmetric) {
  const std::vector<Polygon2> shapes{disk(), triangle(), square(), l_shape(), star(), ellipse(1.0, 1.3)};
  for (size_t i = 0; i < shapes.size(); ++i) {
    for (size_t j = i + 1; j < shapes.size(); ++j) {
      const double forward = shape_context_cost(shapes[i], shapes[j]);
      const double backward = shape_context_cost(shapes[j], shapes[i]);
      EXPECT_GT(forward, 0.0) << i << " " << j;
      EXPECT_NEAR(forward, backward, 1e-6) << i << " " << j;
    }
  }
}

// Chi-squared distance between row i of a and row j of b, in double.
double chi_squared(const ShapeDescriptor& a, int i, const ShapeDescriptor& b, int j) {
  double sum = 0.0;
  for (int k = 0; k < a.histograms.cols(); ++k) {
    const double h = a.histograms(i, k), g = b.histograms(j, k);
    if (h + g > 0.0) sum += (h - g) * (h - g) / (h + g);
  }
  return 0.5 * sum;
}

TEST(ShapeContext, MatchingIsTheOptimalAssignment) {
  // Few samples, so that every one-to-one matching can be tried.
  ShapeContextOptions options;
  options.samples = 8;
  const std::vector<Polygon2> shapes{l_shape(), star(), triangle(), rotated_about_origin(l_shape(), 2.0),
                                     ellipse(1.0, 2.0)};
  for (size_t s = 0; s + 1 < shapes.size(); ++s) {
    const ShapeDescriptor a = describe_shape(shapes[s], options), b = describe_shape(shapes[s + 1], options);
    std::vector<int> order{0, 1, 2, 3, 4, 5, 6, 7};
    double best = std::numeric_limits<double>::infinity();
    do {
      double total = 0.0;
      for (int i = 0; i < 8; ++i) total += chi_squared(a, i, b, order[i]);
      best = std::min(best, total / 8);
    } while (std::next_permutation(order.begin(), order.end()));
    EXPECT_NEAR(shape_context_cost(a, b), best, 1e-6) << s;
  }
}

// The descriptor with its samples listed in another order.
ShapeDescriptor reordered(const ShapeDescriptor& d, const std::vector<int>& order) {
  ShapeDescriptor r = d;
  r.nonzero_begin.assign(1, 0);
  r.nonzero_bins.clear();
  for (size_t i = 0; i < order.size(); ++i) {
    r.points[i] = d.points[order[i]];
    r.histograms.row(i) = d.histograms.row(order[i]);
    r.row_sums(i) = d.row_sums(order[i]);
    for (int k = 0; k < d.histograms.cols(); ++k)
      if (r.histograms(i, k) > 0.0f) r.nonzero_bins.push_back(k);
    r.nonzero_begin.push_back(static_cast<int>(r.nonzero_bins.size()));
  }
  return r;
}

TEST(ShapeContext, CostDoesNotDependOnTheSamplesOrder) {
  const ShapeDescriptor a = describe_shape(l_shape()), b = describe_shape(ellipse(1.0, 1.4));
  std::vector<int> order(100);
  for (int i = 0; i < 100; ++i) order[i] = (37 * i + 11) % 100;  // a permutation: 37 is prime to 100
  const double cost = shape_context_cost(a, b);
  EXPECT_NEAR(shape_context_cost(a, reordered(b, order)), cost, 1e-6);
  EXPECT_NEAR(shape_context_cost(reordered(a, order), b), cost, 1e-6);
  // Matching samples by index would cost more.
  double by_index = 0.0;
  for (int i = 0; i < 100; ++i) by_index += chi_squared(a, i, b, i);
  EXPECT_LT(cost, by_index / 100);
}

TEST(ShapeContext, CostChangesContinuouslyWithTheOutline) {
  // A small change of the outline gives a small change of the cost (no jump
  // when the start point moves or a sample crosses a bin edge). Measured:
  // steps up to 2e-5 here; 4e-4 with hard bins.
  const ShapeDescriptor pattern = describe_shape(star());
  double previous = shape_context_cost(describe_shape(ellipse(1.0, 1.2, 24)), pattern);
  for (int k = 1; k <= 50; ++k) {
    const double cost = shape_context_cost(describe_shape(ellipse(1.0, 1.2 + 0.001 * k, 24)), pattern);
    EXPECT_NEAR(cost, previous, 1e-4) << k;
    previous = cost;
  }
}

TEST(ShapeContext, SameResultsOnSeveralThreads) {
  const ShapeDescriptor pattern = describe_shape(l_shape());
  std::vector<Polygon2> outlines;
  for (int k = 0; k < 16; ++k) outlines.push_back(ellipse(1.0, 1.0 + 0.1 * k, 20 + k));
  std::vector<double> serial;
  for (const Polygon2& outline : outlines) serial.push_back(shape_context_cost(describe_shape(outline), pattern));
  std::vector<double> parallel(outlines.size());
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (size_t k = t; k < outlines.size(); k += 4)
        parallel[k] = shape_context_cost(describe_shape(outlines[k]), pattern);
    });
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(parallel, serial);
}

TEST(ShapeContext, DegenerateInputThrows) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_NE(error_message([] { sample_contour({{0, 0}, {1, 0}}, 100); }).find("at least 3 vertices"),
            std::string::npos);
  EXPECT_NE(error_message([] { describe_shape({{0, 0}, {1, 1}, {2, 2}}); }).find("zero area"), std::string::npos);
  EXPECT_NE(error_message([] { describe_shape({{0, 0}, {0, 0}, {0, 0}}); }).find("zero area"), std::string::npos);
  EXPECT_NE(error_message([&] { describe_shape({{0, 0}, {1, nan}, {0, 1}}); }).find("vertex 1 is not a finite"),
            std::string::npos);
  EXPECT_NE(error_message([&] { shape_context_cost(square(), {{0, 0}, {inf, 0}, {0, 1}}); }).find("finite"),
            std::string::npos);
  EXPECT_NE(error_message([] { sample_contour(square(), 2); }).find("samples"), std::string::npos);

  ShapeContextOptions bad;
  bad.inner_radius = 3.0;
  EXPECT_NE(error_message([&] { describe_shape(square(), bad); }).find("radii"), std::string::npos);
  bad = {};
  bad.angular_bins = 0;
  EXPECT_NE(error_message([&] { describe_shape(square(), bad); }).find("bins"), std::string::npos);

  ShapeContextOptions fewer;
  fewer.samples = 50;
  EXPECT_NE(error_message([&] { shape_context_cost(describe_shape(square()), describe_shape(disk(), fewer)); })
                .find("different options"),
            std::string::npos);
  EXPECT_NE(error_message([] { shape_context_cost(ShapeDescriptor{}, ShapeDescriptor{}); }).find("empty"),
            std::string::npos);
}

double opencv_cost(const Polygon2& a, const Polygon2& b) {
  auto points = [](const Polygon2& p) {
    std::vector<cv::Point2f> out;
    for (const Vec2& v : sample_contour(p, 100)) out.emplace_back(static_cast<float>(v.x()), static_cast<float>(v.y()));
    return out;
  };
  return cv::createShapeContextDistanceExtractor()->computeDistance(points(a), points(b));
}

TEST(ShapeContext, OrdersPairsAsOpenCVDoes) {
  // Only the order is compared: OpenCV's distance also fits a thin-plate
  // spline and weighs in its bending energy, so its values differ from ours.
  const std::vector<Polygon2> others{ellipse(1.0, 1.1), ellipse(1.0, 1.5), triangle(), rectangle(3.0, 1.0)};
  std::vector<double> ours, opencv;
  for (const Polygon2& other : others) {
    ours.push_back(shape_context_cost(disk(), other));
    opencv.push_back(opencv_cost(disk(), other));
  }
  for (size_t i = 0; i + 1 < others.size(); ++i) {
    EXPECT_LT(opencv[i], opencv[i + 1]) << i;
    EXPECT_LT(ours[i], ours[i + 1]) << i;
  }
  EXPECT_EQ(opencv_cost(disk(), disk()), 0.0);
}

}  // namespace
}  // namespace popup
