// GpuEvaluator of the CUDA build: the CPU stages on worker threads, the
// rasters, the shape-context matching and the collision tests in kernels.cu.
#include "popup/gpu_evaluation.h"

#include <algorithm>
#include <optional>
#include <stdexcept>

#include "kernels.h"
#include "popup/collision.h"
#include "popup/error.h"
#include "popup/motion.h"
#include "worker_pool.h"

namespace popup {

std::string gpu_unavailable_reason() { return cuda::Kernels::unavailable_reason(); }

namespace {

// Runs work(i) for i in [0, n) on the pool; failed(i) where work(i) throws
// (a failure deep inside a library rules that design out, as
// EnergyModel::evaluate's caller does).
template <typename Work, typename Failed>
void parallel_for(WorkerPool& pool, size_t n, const Work& work, const Failed& failed) {
  pool.run(n, [&](size_t i) {
    try {
      work(i);
    } catch (const std::exception&) {
      failed(i);
    }
  });
}

void append_pose(std::vector<double>& out, const Pose& pose) {
  const Eigen::Matrix3d& r = pose.linear();
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 3; ++col) out.push_back(r(row, col));
  for (int k = 0; k < 3; ++k) out.push_back(pose.translation()[k]);
}

// What one individual carries from one stage to the next.
struct Individual {
  const Mechanism* mechanism = nullptr;
  EnergyTerms terms;
  FlatLayout layouts[2];
  double cell_area = 0.0;
  bool rastered = false;
  bool shaped = false;  // the area terms left it within the bound
  std::optional<ShapeDescriptor> outlines[2];
  double shape_cost[2] = {1.0, 1.0};  // an outline not described costs 1
  // The motion and the triangle pairs to test, packed as CollisionBatch
  // wants them but local to this individual.
  bool collides_checked = false;
  int samples = 0;
  std::vector<double> poses;
  std::vector<int> patch_body, vertex_end;  // vertex_end: one past each patch's last vertex
  std::vector<double> vertices;
  std::vector<int> triangles;
  std::vector<unsigned> tasks;
};

cuda::Grid grid_of(const EnergyModel& model) {
  cuda::Grid g;
  g.width = model.grid_width();
  g.height = model.grid_height();
  g.mm_per_px = model.options().raster_mm;
  g.origin_x = model.grid_bounds()[0];
  g.origin_y = model.grid_bounds()[3];
  return g;
}

}  // namespace

struct GpuEvaluator::Impl {
  const EnergyModel& model;
  cuda::Grid grid;
  cuda::Kernels kernels;
  std::unique_ptr<WorkerPool> pool;  // the CPU stages' threads, kept between batches
  explicit Impl(const EnergyModel& m) : model(m), grid(grid_of(m)), kernels(grid, m.pattern_mask(0), m.pattern_mask(1)) {
    std::vector<float> histograms[2], sums[2];
    for (int st = 0; st < 2; ++st) {
      const ShapeDescriptor& d = m.pattern_descriptor(st);
      histograms[st].assign(d.histograms.data(), d.histograms.data() + d.histograms.size());
      sums[st].assign(d.row_sums.data(), d.row_sums.data() + d.row_sums.size());
    }
    const ShapeDescriptor& d = m.pattern_descriptor(0);
    kernels.set_patterns(static_cast<int>(d.histograms.rows()), static_cast<int>(d.histograms.cols()), histograms, sums);
  }
};

GpuEvaluator::GpuEvaluator(const EnergyModel& model) {
  try {
    impl_ = std::make_unique<Impl>(model);
  } catch (const std::runtime_error& e) {
    throw Error(std::string("no GPU evaluation: ") + e.what());
  }
}

GpuEvaluator::~GpuEvaluator() = default;

std::string GpuEvaluator::device_name() const { return impl_->kernels.device_name(); }

std::vector<EnergyTerms> GpuEvaluator::evaluate(const std::vector<const Mechanism*>& batch,
                                                const std::vector<double>& give_up_at, unsigned threads) const {
  if (give_up_at.size() != batch.size()) throw Error("GPU evaluation: one bound per design is needed");
  // Larger batches go in slices: the kernels' grids and memory stay bounded.
  constexpr size_t kSlice = 8192;
  if (batch.size() > kSlice) {
    std::vector<EnergyTerms> out;
    for (size_t begin = 0; begin < batch.size(); begin += kSlice) {
      const long first = static_cast<long>(begin), last = static_cast<long>(std::min(batch.size(), begin + kSlice));
      const std::vector<const Mechanism*> slice(batch.begin() + first, batch.begin() + last);
      const std::vector<double> bounds(give_up_at.begin() + first, give_up_at.begin() + last);
      const std::vector<EnergyTerms> part = evaluate(slice, bounds, threads);
      out.insert(out.end(), part.begin(), part.end());
    }
    return out;
  }
  const EnergyModel& model = impl_->model;
  const EnergyOptions& options = model.options();
  if (!impl_->pool || impl_->pool->threads() != std::max(1u, threads))
    impl_->pool = std::make_unique<WorkerPool>(std::max(1u, threads));
  WorkerPool& pool = *impl_->pool;
  std::vector<Individual> all(batch.size());
  auto rule_out = [](Individual& d) {
    d.terms = EnergyTerms{};
    d.terms.valid = false;
    d.terms.E = d.terms.objective = kInvalidEnergy;
    d.rastered = d.shaped = d.collides_checked = false;
  };

  // The flat layouts, on the CPU.
  parallel_for(pool, all.size(), [&](size_t i) {
    Individual& d = all[i];
    d.mechanism = batch[i];
    if (!d.mechanism) return rule_out(d);
    d.rastered = model.flat_layouts(*d.mechanism, d.layouts, d.cell_area, d.terms);
  }, [&](size_t i) { rule_out(all[i]); });

  // Both rasters and the area and flip counts, on the GPU.
  cuda::RasterBatch rasters;
  std::vector<size_t> rastered;
  for (size_t i = 0; i < all.size(); ++i) {
    Individual& d = all[i];
    if (!d.rastered) continue;
    rastered.push_back(i);
    const Mechanism& m = *d.mechanism;
    const std::vector<Pose> end = body_poses(m, 1.0);
    for (size_t p = 0; p < m.patches.size(); ++p) {
      for (int st = 0; st < 2; ++st) {
        for (const Vec2& v : d.layouts[st].polygons[p]) {
          rasters.vertices[st].push_back(v.x());
          rasters.vertices[st].push_back(v.y());
        }
        rasters.vertex_begin[st].push_back(static_cast<int>(rasters.vertices[st].size() / 2));
        for (int k = 0; k < 3; ++k) rasters.height[st].push_back(d.layouts[st].height[p][k]);
      }
      rasters.end_face.push_back(d.layouts[1].face[p]);
      append_pose(rasters.end_pose, end[m.patches[p].body]);
    }
    rasters.patch_begin.push_back(static_cast<int>(rasters.end_face.size()));
  }
  std::vector<long long> counts;
  std::vector<unsigned char> coverage;
  try {
    impl_->kernels.rasters(rasters, counts, coverage);
  } catch (const std::runtime_error& e) {
    throw Error(std::string("GPU evaluation failed: ") + e.what());
  }

  // Ea and Ef, then (where the bound allows) the covered outlines' descriptors, on the CPU.
  const cuda::Grid& grid = impl_->grid;
  const size_t pixels = static_cast<size_t>(grid.width) * grid.height;
  const CollisionOptions& collision = options.collision;
  MotionOptions sampling;
  sampling.min_samples = collision.min_samples;
  sampling.max_step_mm = collision.max_step_mm;
  sampling.max_samples = collision.max_samples;
  parallel_for(pool, rastered.size(), [&](size_t r) {
    Individual& d = all[rastered[r]];
    AreaCounts area;
    const long long* counted = counts.data() + r * cuda::kCountsPerIndividual;
    area.redundant[0] = counted[0], area.redundant[1] = counted[1];
    area.unrepresented[0] = counted[2], area.unrepresented[1] = counted[3];
    area.same_side = counted[4];
    model.add_area_terms(area, d.cell_area, d.terms);
    if (EnergyModel::give_up(d.terms, give_up_at[rastered[r]])) return;
    d.shaped = true;
    for (int st = 0; st < 2; ++st) {
      VisibilityRaster view;
      view.width = grid.width;
      view.height = grid.height;
      view.mm_per_px = grid.mm_per_px;
      view.origin_mm = Vec2(grid.origin_x, grid.origin_y);
      const unsigned char* covered = coverage.data() + (2 * r + st) * pixels;
      view.patch.resize(pixels);
      for (size_t p = 0; p < pixels; ++p) view.patch[p] = covered[p] ? 0 : -1;
      d.outlines[st] = model.describe_covered(view);
    }
  }, [&](size_t r) { rule_out(all[rastered[r]]); });

  // The shape-context matching, on the GPU.
  cuda::ShapeBatch shapes;
  std::vector<std::pair<size_t, int>> described;  // individual and state of each outline
  for (size_t i = 0; i < all.size(); ++i)
    for (int st = 0; st < 2; ++st) {
      const std::optional<ShapeDescriptor>& outline = all[i].outlines[st];
      if (!all[i].shaped || !outline) continue;
      described.emplace_back(i, st);
      shapes.state.push_back(st);
      shapes.nonzero_offset.push_back(shapes.nonzero_offset.back() + static_cast<int>(outline->nonzero_bins.size()));
    }
  const size_t rows = static_cast<size_t>(model.options().shape_context.samples);
  shapes.nonzero_begin.resize(described.size() * (rows + 1));
  shapes.nonzero_bins.resize(static_cast<size_t>(shapes.nonzero_offset.back()));
  shapes.nonzero_values.resize(shapes.nonzero_bins.size());
  parallel_for(pool, described.size(), [&](size_t k) {
    const ShapeDescriptor& outline = *all[described[k].first].outlines[described[k].second];
    const long offset = shapes.nonzero_offset[k];
    std::copy(outline.nonzero_begin.begin(), outline.nonzero_begin.end(),
              shapes.nonzero_begin.begin() + static_cast<long>(k * (rows + 1)));
    std::copy(outline.nonzero_bins.begin(), outline.nonzero_bins.end(), shapes.nonzero_bins.begin() + offset);
    // The value of each nonzero bin, row by row (histograms are column-major).
    const float* columns = outline.histograms.data();
    for (size_t i = 0; i < rows; ++i)
      for (int z = outline.nonzero_begin[i]; z < outline.nonzero_begin[i + 1]; ++z)
        shapes.nonzero_values[static_cast<size_t>(offset + z)] =
            columns[static_cast<size_t>(outline.nonzero_bins[static_cast<size_t>(z)]) * rows + i];
  }, [](size_t) {});
  std::vector<double> shape_costs;
  try {
    impl_->kernels.shape_costs(shapes, shape_costs);
  } catch (const std::runtime_error& e) {
    throw Error(std::string("GPU evaluation failed: ") + e.what());
  }
  for (size_t k = 0; k < described.size(); ++k) all[described[k].first].shape_cost[described[k].second] = shape_costs[k];

  // Where the bound allows, the sampled motion and what to test, on the CPU.
  parallel_for(pool, rastered.size(), [&](size_t r) {
    Individual& d = all[rastered[r]];
    if (!d.shaped) return;
    // As add_shape_term: the second state counts only if the first leaves E within the bound.
    const double bound = give_up_at[rastered[r]];
    model.set_shape_term(0.0 + d.shape_cost[0], d.terms);
    if (EnergyModel::give_up(d.terms, bound)) return;
    model.set_shape_term(0.0 + d.shape_cost[0] + d.shape_cost[1], d.terms);
    if (EnergyModel::give_up(d.terms, bound)) return;
    d.terms.collision_free = true;
    if (!options.check_collisions) return;
    double largest_step = 0.0;
    std::vector<std::vector<Pose>> poses;  // at every sample
    adaptive_samples(*d.mechanism, sampling, &largest_step, &poses);
    if (collision.require_step_bound && largest_step > collision.max_step_mm) {
      d.terms.collision_free = false;
      d.terms.E += kCollisionPenalty;
      d.terms.objective += kCollisionPenalty;
      return;
    }
    // The flat states themselves are contacts, not crossings.
    const Mechanism& m = *d.mechanism;
    for (size_t k = 1; k + 1 < poses.size(); ++k)
      for (const Pose& pose : poses[k]) append_pose(d.poses, pose);
    d.samples = poses.size() > 2 ? static_cast<int>(poses.size()) - 2 : 0;
    std::vector<int> first_triangle;
    for (const Patch& patch : m.patches) {
      const int first_vertex = static_cast<int>(d.vertices.size() / 2);
      d.patch_body.push_back(patch.body);
      for (const Vec2& v : patch.polygon) {
        d.vertices.push_back(v.x());
        d.vertices.push_back(v.y());
      }
      d.vertex_end.push_back(static_cast<int>(d.vertices.size() / 2));
      first_triangle.push_back(static_cast<int>(d.triangles.size() / 4));
      for (const std::array<int, 3>& t : triangulate(patch.polygon)) {
        for (int k : t) d.triangles.push_back(first_vertex + k);
        d.triangles.push_back(static_cast<int>(d.patch_body.size()) - 1);
      }
    }
    first_triangle.push_back(static_cast<int>(d.triangles.size() / 4));
    if (first_triangle.back() > 0xffff) {
      // Beyond the kernel's 16-bit triangle indices: test this one here.
      d.terms.collision_free = find_collisions(m, collision).collision_free;
      if (!d.terms.collision_free) {
        d.terms.E += kCollisionPenalty;
        d.terms.objective += kCollisionPenalty;
      }
      return;
    }
    const std::vector<std::vector<bool>> exempt = exempt_body_pairs(m);
    const size_t n = m.patches.size();
    for (size_t a = 0; a < n; ++a)
      for (size_t b = a + 1; b < n; ++b) {
        if (exempt[m.patches[a].body][m.patches[b].body] || slit_pair(m, static_cast<int>(a), static_cast<int>(b)))
          continue;
        for (int ta = first_triangle[a]; ta < first_triangle[a + 1]; ++ta)
          for (int tb = first_triangle[b]; tb < first_triangle[b + 1]; ++tb)
            d.tasks.push_back(static_cast<unsigned>(ta) << 16 | static_cast<unsigned>(tb));
      }
    d.collides_checked = true;
  }, [&](size_t r) { rule_out(all[rastered[r]]); });

  // Collisions over the motion, on the GPU: the pieces laid end to end
  // (offsets first, then the copies on every core).
  cuda::CollisionBatch motion;
  motion.tolerance_mm = collision.tolerance_mm;
  motion.ground_collision = collision.ground_collision;
  std::vector<size_t> checked;
  struct Offsets {
    size_t poses, patches, vertices, triangles, tasks;
  };
  std::vector<Offsets> offsets;
  Offsets total{0, 0, 0, 0, 0};
  for (size_t i = 0; i < all.size(); ++i) {
    const Individual& d = all[i];
    if (!d.collides_checked) continue;
    checked.push_back(i);
    offsets.push_back(total);
    motion.body_count.push_back(d.mechanism->body_count);
    motion.pose_begin.push_back(static_cast<long long>(total.poses / 12));
    total.poses += d.poses.size();
    total.patches += d.patch_body.size();
    total.vertices += d.vertices.size();
    total.triangles += d.triangles.size();
    total.tasks += d.tasks.size();
    motion.sample_begin.push_back(motion.sample_begin.back() + d.samples);
    motion.patch_begin.push_back(static_cast<int>(total.patches));
    motion.triangle_begin.push_back(static_cast<int>(total.triangles / 4));
    motion.task_begin.push_back(static_cast<int>(total.tasks));
  }
  motion.poses.resize(total.poses);
  motion.patch_body.resize(total.patches);
  motion.vertex_begin.resize(total.patches + 1, 0);
  motion.vertices.resize(total.vertices);
  motion.triangles.resize(total.triangles);
  motion.tasks.resize(total.tasks);
  parallel_for(pool, checked.size(), [&](size_t c) {
    const Individual& d = all[checked[c]];
    const Offsets& o = offsets[c];
    std::copy(d.poses.begin(), d.poses.end(), motion.poses.begin() + static_cast<long>(o.poses));
    std::copy(d.patch_body.begin(), d.patch_body.end(), motion.patch_body.begin() + static_cast<long>(o.patches));
    for (size_t p = 0; p < d.vertex_end.size(); ++p)
      motion.vertex_begin[o.patches + p + 1] = static_cast<int>(o.vertices / 2) + d.vertex_end[p];
    std::copy(d.vertices.begin(), d.vertices.end(), motion.vertices.begin() + static_cast<long>(o.vertices));
    std::copy(d.triangles.begin(), d.triangles.end(), motion.triangles.begin() + static_cast<long>(o.triangles));
    std::copy(d.tasks.begin(), d.tasks.end(), motion.tasks.begin() + static_cast<long>(o.tasks));
  }, [](size_t) {});
  std::vector<int> hits;
  try {
    impl_->kernels.collisions(motion, hits);
  } catch (const std::runtime_error& e) {
    throw Error(std::string("GPU evaluation failed: ") + e.what());
  }
  for (size_t c = 0; c < checked.size(); ++c)
    if (hits[c]) {
      EnergyTerms& t = all[checked[c]].terms;
      t.collision_free = false;
      t.E += kCollisionPenalty;
      t.objective += kCollisionPenalty;
    }

  std::vector<EnergyTerms> out;
  out.reserve(all.size());
  for (Individual& d : all) out.push_back(d.terms);
  return out;
}

}  // namespace popup
