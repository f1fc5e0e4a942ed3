// The GPU side of gpu_evaluation.h: flat arrays in, counts and flags out.
// Plain C++ (no CUDA types), so that the packing code builds with the
// host compiler. Indices inside one individual are local to it; the
// `*_begin` arrays (one longer than their items) say where each item's
// entries start in the flat array after them.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace popup::cuda {

// The raster grid of the energy model (energy.h): pixel centres at
// origin + (col + 0.5, -(row + 0.5)) * mm_per_px.
struct Grid {
  int width = 0, height = 0;
  double mm_per_px = 1.0;
  double origin_x = 0.0, origin_y = 0.0;
};

// Both flat states of every individual.
struct RasterBatch {
  std::vector<int> patch_begin{0};                // per individual
  std::vector<int> vertex_begin[2] = {{0}, {0}};  // per patch, in each state
  std::vector<double> vertices[2];                // x, y on the page
  std::vector<double> height[2];                  // 3 per patch: c0 + c1 x + c2 y
  std::vector<int> end_face;                      // per patch, +1 front up at the end
  std::vector<double> end_pose;                   // 12 per patch: its body at t = 1, rotation rows then translation
  int individuals() const { return static_cast<int>(patch_begin.size()) - 1; }
};

// Per individual: redundant[2], unrepresented[2], same_side.
constexpr int kCountsPerIndividual = 5;

// The motion of every individual at its interior samples.
struct CollisionBatch {
  std::vector<int> sample_begin{0};   // per individual
  std::vector<int> body_count;        // per individual
  std::vector<long long> pose_begin;  // per individual: its first pose (of 12 doubles) in `poses`
  std::vector<double> poses;          // [sample][body] x 12
  std::vector<int> patch_begin{0};    // per individual
  std::vector<int> patch_body;        // per patch
  std::vector<int> vertex_begin{0};   // per patch
  std::vector<double> vertices;       // x, y in the flat layout
  std::vector<int> triangle_begin{0};  // per individual
  std::vector<int> triangles;          // 4 per triangle: 3 vertex indices and the patch, local to the individual
  std::vector<int> task_begin{0};      // per individual
  std::vector<unsigned> tasks;         // triangle pairs to test, (a << 16) | b, local
  double tolerance_mm = 1e-4;
  bool ground_collision = false;
  int individuals() const { return static_cast<int>(sample_begin.size()) - 1; }
};

// Each described outline against its pattern's descriptor (shape_context.h):
// the nonzero bins of each row of the outline's histograms and their values.
struct ShapeBatch {
  std::vector<int> state;              // per outline: the pattern it is matched to, 0 or 1
  std::vector<int> nonzero_begin;      // samples + 1 per outline, local to its nonzero entries
  std::vector<int> nonzero_offset{0};  // per outline: where its nonzero entries start
  std::vector<int> nonzero_bins;
  std::vector<float> nonzero_values;
  int outlines() const { return static_cast<int>(state.size()); }
};

class Kernels {
 public:
  // Throws std::runtime_error when no device can be used.
  Kernels(const Grid& grid, const std::vector<unsigned char>& mask0, const std::vector<unsigned char>& mask1);
  ~Kernels();
  Kernels(const Kernels&) = delete;
  Kernels& operator=(const Kernels&) = delete;

  // Counts (kCountsPerIndividual each) and coverage ([individual][state][pixel], 1 covered).
  void rasters(const RasterBatch& batch, std::vector<long long>& counts, std::vector<unsigned char>& coverage);
  // 1 per individual where two patches cross (or one goes below the page) at some sample.
  void collisions(const CollisionBatch& batch, std::vector<int>& hits);
  // The two patterns' descriptors: histograms (samples x bins, column-major) and row sums.
  void set_patterns(int samples, int bins, const std::vector<float> histograms[2], const std::vector<float> row_sums[2]);
  // The mean matched chi-squared distance of each outline (shape_context_cost).
  void shape_costs(const ShapeBatch& batch, std::vector<double>& costs);
  std::string device_name() const;

  // Empty when a device is there; otherwise why not.
  static std::string unavailable_reason();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace popup::cuda
