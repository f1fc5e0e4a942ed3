#include "popup/shape_context.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "popup/error.h"

namespace popup {

namespace {

void check_polygon(const Polygon2& polygon) {
  if (polygon.size() < 3)
    throw Error("shape context: an outline needs at least 3 vertices, got " + std::to_string(polygon.size()));
  for (size_t i = 0; i < polygon.size(); ++i)
    if (!polygon[i].allFinite())
      throw Error("shape context: outline vertex " + std::to_string(i) + " is not a finite point");
  Vec2 low = polygon[0], high = polygon[0];
  for (const Vec2& p : polygon) {
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  }
  // Relative to the size, so that tiny but proper outlines still count.
  const double diagonal_squared = (high - low).squaredNorm();
  if (!(std::abs(signed_area(polygon)) > 1e-12 * diagonal_squared))
    throw Error("shape context: the outline has zero area");
}

void check_options(const ShapeContextOptions& options) {
  if (options.samples < 3)
    throw Error("shape context: samples must be at least 3, got " + std::to_string(options.samples));
  if (options.radial_bins < 1 || options.angular_bins < 1)
    throw Error("shape context: radial_bins and angular_bins must be at least 1");
  if (!(options.inner_radius > 0.0) || !(options.outer_radius > options.inner_radius) ||
      !std::isfinite(options.outer_radius))
    throw Error("shape context: radii must satisfy 0 < inner_radius < outer_radius < infinity");
}

bool same_options(const ShapeContextOptions& a, const ShapeContextOptions& b) {
  return a.samples == b.samples && a.radial_bins == b.radial_bins && a.angular_bins == b.angular_bins &&
         a.inner_radius == b.inner_radius && a.outer_radius == b.outer_radius && a.soft_bins == b.soft_bins;
}

// The share of one continuous bin coordinate that goes to each of the two
// bins it lies between (a weight may be 0). Hard bins give one bin weight 1.
struct Shares {
  int low = 0, high = 0;
  float low_weight = 0.0f, high_weight = 0.0f;
};

// Ring of a continuous radial coordinate u (ring k spans [k, k + 1); below 0
// is the innermost ring). False when the point is out of range.
inline bool radial_shares(float u, int rings, bool soft, Shares& s) {
  if (!soft) {
    if (!(u < static_cast<float>(rings))) return false;
    s.low = s.high = u < 0.0f ? 0 : std::min(static_cast<int>(u), rings - 1);
    s.low_weight = 1.0f;
    s.high_weight = 0.0f;
    return true;
  }
  // Linear between ring centres; past the last centre the share goes to a
  // ring beyond the range that is not kept, so samples fade out.
  const float v = u - 0.5f;
  if (!(v > 0.0f)) {
    s.low = s.high = 0;
    s.low_weight = 1.0f;
    s.high_weight = 0.0f;
    return true;
  }
  if (!(v < static_cast<float>(rings))) return false;
  s.low = static_cast<int>(v);
  const float f = v - static_cast<float>(s.low);
  s.low_weight = 1.0f - f;
  s.high = s.low + 1;
  s.high_weight = f;
  if (s.high == rings) {
    s.high = s.low;
    s.high_weight = 0.0f;
  }
  return true;
}

// Sector of a continuous angular coordinate u in [0, sectors).
inline Shares angular_shares(float u, int sectors, bool soft) {
  Shares s;
  if (!soft) {
    s.low = s.high = std::min(static_cast<int>(u), sectors - 1);
    s.low_weight = 1.0f;
    return s;
  }
  // Linear between sector centres, cyclically.
  const float v = u - 0.5f;
  if (v < 0.0f) {
    s.low = sectors - 1;
    s.high = 0;
    s.high_weight = v + 1.0f;
  } else {
    s.low = std::min(static_cast<int>(v), sectors - 1);
    s.high = s.low + 1 == sectors ? 0 : s.low + 1;
    s.high_weight = v - static_cast<float>(s.low);
  }
  s.low_weight = 1.0f - s.high_weight;
  return s;
}

inline void add_shares(float* row, const Shares& ring, const Shares& sector, int sectors) {
  float* low_ring = row + ring.low * sectors;
  float* high_ring = row + ring.high * sectors;
  low_ring[sector.low] += ring.low_weight * sector.low_weight;
  low_ring[sector.high] += ring.low_weight * sector.high_weight;
  high_ring[sector.low] += ring.high_weight * sector.low_weight;
  high_ring[sector.high] += ring.high_weight * sector.high_weight;
}

// Angle of (x, y) in [0, 1) turns, within about 2e-6 turn (1e-5 rad: far
// below a bin's width), several times faster than std::atan2. The octant is
// folded in with copysign rather than branches, which random directions
// would mispredict.
inline float turns(float x, float y) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float t = std::min(ax, ay) / std::max(std::max(ax, ay), std::numeric_limits<float>::min());
  const float t2 = t * t;
  // Abramowitz and Stegun 4.4.49 for atan on [0, 1], scaled to turns.
  constexpr float to_turns = static_cast<float>(1.0 / (2.0 * kPi));
  float a = t * (0.9998660f + t2 * (-0.3302995f + t2 * (0.1801410f + t2 * (-0.0851330f + t2 * 0.0208351f)))) *
            to_turns;
  a = (0.125f - std::copysign(0.125f, ax - ay)) + std::copysign(a, ax - ay);  // ay > ax: a quarter less a
  a = 0.25f - std::copysign(0.25f - a, x);                                   // x < 0: a half less a
  a = 0.5f - std::copysign(0.5f - a, y);                                     // y < 0: a whole less a
  return a < 1.0f ? a : 0.0f;
}

// Minimum-cost perfect matching of an n x n cost matrix (row-major), by the
// algorithm of Jonker and Volgenant (1987), O(n^3): column reduction and
// reduction transfer assign most rows cheaply, then a shortest augmenting
// path (Dijkstra on reduced costs) assigns each row left. Their augmenting
// row reduction is left out: on these matrices it crept along in thousands
// of tiny steps and made matching two to three times slower. Only column
// prices v are kept: a matched row's reduced costs c(i, j) - v[j] are
// smallest at its column. Returns the column of each row.
std::vector<int> optimal_assignment(const std::vector<float>& cost_matrix, int n) {
  const double infinity = std::numeric_limits<double>::infinity();
  auto cost = [&](int row, int column) {
    return static_cast<double>(cost_matrix[static_cast<size_t>(row) * n + column]);
  };
  std::vector<double> v(n), distance(n);
  std::vector<int> column_of_row(n, -1), row_of_column(n, -1), times_chosen(n, 0);
  std::vector<int> free_rows, column_list(n), predecessor(n);

  // Column reduction: each column's price is its smallest cost (the first
  // row with it); columns in reverse order (as JV do), a row takes the
  // first column that chose it.
  std::vector<int> best_row(n, 0);
  for (int j = 0; j < n; ++j) v[j] = cost(0, j);
  for (int i = 1; i < n; ++i) {
    const float* row = &cost_matrix[static_cast<size_t>(i) * n];
    for (int j = 0; j < n; ++j)
      if (row[j] < v[j]) {
        v[j] = row[j];
        best_row[j] = i;
      }
  }
  for (int j = n - 1; j >= 0; --j) {
    const int i = best_row[j];
    if (++times_chosen[i] == 1) {
      column_of_row[i] = j;
      row_of_column[j] = i;
    }
  }
  // Reduction transfer: a row chosen once lowers its column's price as far
  // as the row's second-best column allows.
  for (int i = 0; i < n; ++i) {
    if (times_chosen[i] == 0) {
      free_rows.push_back(i);
    } else if (times_chosen[i] == 1) {
      const float* row = &cost_matrix[static_cast<size_t>(i) * n];
      const int own = column_of_row[i];
      double second = infinity;
      for (int j = 0; j < n; ++j)
        if (j != own) second = std::min(second, row[j] - v[j]);
      v[own] -= second - (row[own] - v[own]);
    }
  }

  // Shortest augmenting path from each free row.
  for (const int start_row : free_rows) {
    for (int j = 0; j < n; ++j) {
      distance[j] = cost(start_row, j) - v[j];
      predecessor[j] = start_row;
      column_list[j] = j;
    }
    // column_list: [0, low) done, [low, up) at the current minimum distance
    // and still to scan, [up, n) not reached yet.
    int low = 0, up = 0, last_done = 0, end_column = -1;
    double minimum = 0.0;
    while (end_column < 0) {
      if (up == low) {
        last_done = low;
        minimum = distance[column_list[up++]];
        for (int k = up; k < n; ++k) {
          const int j = column_list[k];
          const double h = distance[j];
          if (h <= minimum) {
            if (h < minimum) {
              up = low;
              minimum = h;
            }
            column_list[k] = column_list[up];
            column_list[up++] = j;
          }
        }
        for (int k = low; k < up; ++k)
          if (row_of_column[column_list[k]] < 0) {
            end_column = column_list[k];
            break;
          }
        if (end_column >= 0) break;
      }
      const int scanned = column_list[low++];
      const int i = row_of_column[scanned];
      const float* row = &cost_matrix[static_cast<size_t>(i) * n];
      const double offset = row[scanned] - v[scanned] - minimum;
      for (int k = up; k < n; ++k) {
        const int j = column_list[k];
        const double through = row[j] - v[j] - offset;
        if (through < distance[j]) {
          predecessor[j] = i;
          if (through == minimum) {
            if (row_of_column[j] < 0) {
              end_column = j;
              break;
            }
            column_list[k] = column_list[up];
            column_list[up++] = j;
          }
          distance[j] = through;
        }
      }
    }
    // Price the finished columns so the path's reduced costs become zero.
    for (int k = 0; k < last_done; ++k) {
      const int j = column_list[k];
      v[j] += distance[j] - minimum;
    }
    // Flip the matching along the path.
    int column = end_column, row;
    do {
      row = predecessor[column];
      row_of_column[column] = row;
      std::swap(column, column_of_row[row]);
    } while (row != start_row);
  }
  return column_of_row;
}

}  // namespace

std::vector<Vec2> sample_contour(const Polygon2& polygon, int samples) {
  check_polygon(polygon);
  if (samples < 3) throw Error("shape context: samples must be at least 3, got " + std::to_string(samples));

  Polygon2 ring = polygon;
  if (signed_area(ring) < 0.0) std::reverse(ring.begin(), ring.end());
  const size_t m = ring.size();

  // Start on the point of the outline nearest the bounding box's lower-left
  // corner: for a convex outline it moves continuously as the outline
  // deforms, where a start vertex would jump (and shift every sample).
  Vec2 corner = ring[0];
  for (const Vec2& p : ring) corner = corner.cwiseMin(p);
  size_t start_edge = 0;
  Vec2 start = ring[0];
  double start_distance = std::numeric_limits<double>::infinity();
  for (size_t e = 0; e < m; ++e) {
    const Vec2& a = ring[e];
    const Vec2& b = ring[(e + 1) % m];
    const double length_squared = (b - a).squaredNorm();
    const double t = length_squared > 0.0 ? (corner - a).dot(b - a) / length_squared : 0.0;
    // Exactly a vertex at the ends, so that both edges at it agree.
    const Vec2 nearest = t <= 0.0 ? a : t >= 1.0 ? b : Vec2(a + t * (b - a));
    const double distance = (nearest - corner).squaredNorm();
    if (distance < start_distance ||
        (distance == start_distance &&
         (nearest.y() < start.y() || (nearest.y() == start.y() && nearest.x() < start.x())))) {
      start_distance = distance;
      start = nearest;
      start_edge = e;
    }
  }
  // The outline from the start point round to the start point (a start on a
  // vertex only adds an edge of zero length).
  Polygon2 from_start;
  from_start.reserve(m + 1);
  from_start.push_back(start);
  for (size_t k = 1; k <= m; ++k) from_start.push_back(ring[(start_edge + k) % m]);
  ring.swap(from_start);
  const size_t edges = ring.size();

  std::vector<double> length(edges);
  double perimeter = 0.0;
  for (size_t e = 0; e < edges; ++e) {
    length[e] = (ring[(e + 1) % edges] - ring[e]).norm();
    perimeter += length[e];
  }
  const double step = perimeter / samples;

  std::vector<Vec2> points;
  points.reserve(static_cast<size_t>(samples));
  size_t edge = 0;
  double edge_start = 0.0;  // arc length at the start of `edge`
  for (int k = 0; k < samples; ++k) {
    const double arc = k * step;
    while (edge + 1 < edges && edge_start + length[edge] <= arc) edge_start += length[edge++];
    const double t = length[edge] > 0.0 ? std::clamp((arc - edge_start) / length[edge], 0.0, 1.0) : 0.0;
    points.push_back(ring[edge] + t * (ring[(edge + 1) % edges] - ring[edge]));
  }
  return points;
}

ShapeDescriptor describe_shape(const Polygon2& outline, const ShapeContextOptions& options) {
  check_options(options);
  ShapeDescriptor d;
  d.options = options;
  d.points = sample_contour(outline, options.samples);
  const int n = static_cast<int>(d.points.size());
  const int rings = options.radial_bins, sectors = options.angular_bins, bins = rings * sectors;

  // Each unordered pair once: it serves both directions.
  const size_t pairs = static_cast<size_t>(n) * static_cast<size_t>(n - 1) / 2;
  Eigen::ArrayXf distance(pairs);
  float* distance_of_pair = distance.data();
  double total = 0.0;
  size_t pair = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j, ++pair) {
      const Vec2 delta = d.points[j] - d.points[i];
      const double length = delta.norm();
      total += length;
      distance_of_pair[pair] = static_cast<float>(length);
    }
  }
  d.mean_distance = total / static_cast<double>(pairs);
  if (!(d.mean_distance > 0.0)) throw Error("shape context: the outline's samples all coincide");

  // Continuous bin coordinates: radial u = rings * log(r / inner) /
  // log(outer / inner) with r the distance over the mean one (vectorised;
  // -inf for coincident samples: innermost ring); angular u = sectors *
  // angle / (2 pi).
  const float radial_scale = static_cast<float>(rings / std::log(options.outer_radius / options.inner_radius));
  const float per_inner_distance = static_cast<float>(1.0 / (options.inner_radius * d.mean_distance));
  const Eigen::ArrayXf radial = radial_scale * (distance * per_inner_distance).log();
  const float full_turn = static_cast<float>(sectors), half_turn = 0.5f * full_turn;
  const bool soft = options.soft_bins;

  const float* radial_of_pair = radial.data();
  std::vector<float> counts(static_cast<size_t>(n) * bins, 0.0f);  // row-major
  pair = 0;
  for (int i = 0; i < n; ++i) {
    float* row_i = &counts[static_cast<size_t>(i) * bins];
    for (int j = i + 1; j < n; ++j, ++pair) {
      Shares ring;
      if (!radial_shares(radial_of_pair[pair], rings, soft, ring)) continue;
      const Vec2 delta = d.points[j] - d.points[i];
      float forward = turns(static_cast<float>(delta.x()), static_cast<float>(delta.y())) * full_turn;
      if (forward >= full_turn) forward -= full_turn;
      float backward = forward + half_turn;  // from j to i: half a turn round
      if (backward >= full_turn) backward -= full_turn;
      add_shares(row_i, ring, angular_shares(forward, sectors, soft), sectors);
      add_shares(&counts[static_cast<size_t>(j) * bins], ring, angular_shares(backward, sectors, soft), sectors);
    }
  }

  d.histograms.resize(n, bins);
  d.row_sums.resize(n);
  d.nonzero_begin.assign(1, 0);
  d.nonzero_bins.clear();
  d.nonzero_bins.reserve(counts.size());
  float* column_major = d.histograms.data();
  for (int i = 0; i < n; ++i) {
    const float* row = &counts[static_cast<size_t>(i) * bins];
    float sum = 0.0f;
    for (int k = 0; k < bins; ++k) sum += row[k];
    if (!(sum > 0.0f)) throw Error("shape context: a sample has no other sample within the outer radius");
    float normalised_sum = 0.0f;
    for (int k = 0; k < bins; ++k) {
      const float h = row[k] / sum;
      column_major[static_cast<size_t>(k) * n + i] = h;
      normalised_sum += h;
      if (h > 0.0f) d.nonzero_bins.push_back(k);
    }
    d.row_sums(i) = normalised_sum;
    d.nonzero_begin.push_back(static_cast<int>(d.nonzero_bins.size()));
  }
  return d;
}

double shape_context_cost(const ShapeDescriptor& a, const ShapeDescriptor& b) {
  if (!same_options(a.options, b.options))
    throw Error("shape context: the two descriptors were made with different options");
  const int n = static_cast<int>(a.histograms.rows());
  const int bins = static_cast<int>(a.histograms.cols());
  auto consistent = [&](const ShapeDescriptor& d) {
    return d.histograms.rows() == n && d.histograms.cols() == bins && d.row_sums.size() == n &&
           d.nonzero_begin.size() == static_cast<size_t>(n) + 1 &&
           d.nonzero_bins.size() == static_cast<size_t>(d.nonzero_begin.back());
  };
  if (n == 0 || bins == 0 || !consistent(a) || !consistent(b))
    throw Error("shape context: a descriptor is empty or inconsistent (make it with describe_shape)");

  // chi2(h, g) = 1/2 sum_k (h_k - g_k)^2 / (h_k + g_k). Over the bins where
  // h_k = 0 the terms are just g_k, whose sum is g's row sum less the g_k
  // already visited: so only the nonzero bins of h need visiting, while equal
  // rows still cancel exactly.
  std::vector<float> cost(static_cast<size_t>(n) * n);
  std::vector<const float*> columns;  // b's columns at a's nonzero bins
  std::vector<float> values;          // a's nonzero values
  const float* a_columns = a.histograms.data();
  const float* b_columns = b.histograms.data();
  const float* b_sums = b.row_sums.data();
  const int blocked = n - n % 8;
  for (int i = 0; i < n; ++i) {
    columns.clear();
    values.clear();
    for (int z = a.nonzero_begin[i]; z < a.nonzero_begin[i + 1]; ++z) {
      const size_t k = static_cast<size_t>(a.nonzero_bins[z]);
      columns.push_back(b_columns + k * n);
      values.push_back(a_columns[k * n + i]);
    }
    const int nonzero = static_cast<int>(values.size());
    float* row = &cost[static_cast<size_t>(i) * n];
    // Eight samples of b at a time (Eigen's fixed-size packets: two
    // independent sums per packet width hide the adds' latency), the sums
    // kept in registers over a's bins.
    for (int j = 0; j < blocked; j += 8) {
      Eigen::Array<float, 8, 1> chi = Eigen::Array<float, 8, 1>::Zero(), visited = chi;
      for (int z = 0; z < nonzero; ++z) {
        const Eigen::Map<const Eigen::Array<float, 8, 1>> g(columns[z] + j);
        const float h = values[z];
        chi += (g - h).square() / (g + h);
        visited += g;
      }
      const Eigen::Map<const Eigen::Array<float, 8, 1>> sums(b_sums + j);
      Eigen::Map<Eigen::Array<float, 8, 1>>(row + j) = (0.5f * (chi + (sums - visited))).max(0.0f);
    }
    for (int j = blocked; j < n; ++j) {
      float chi = 0.0f, visited = 0.0f;
      for (int z = 0; z < nonzero; ++z) {
        const float g = columns[z][j], h = values[z];
        chi += (g - h) * (g - h) / (g + h);
        visited += g;
      }
      row[j] = std::max(0.0f, 0.5f * (chi + (b_sums[j] - visited)));
    }
  }

  const std::vector<int> column_of_row = optimal_assignment(cost, n);
  double total = 0.0;
  for (int i = 0; i < n; ++i) total += cost[static_cast<size_t>(i) * n + column_of_row[i]];
  return total / n;
}

double shape_context_cost(const Polygon2& a, const Polygon2& b, const ShapeContextOptions& options) {
  return shape_context_cost(describe_shape(a, options), describe_shape(b, options));
}

}  // namespace popup
