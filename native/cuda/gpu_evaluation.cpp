// GpuEvaluator of the CUDA build: the CPU stages on worker threads, the
// rasters, the shape-context matching and the collision tests in kernels.cu.
#include "popup/gpu_evaluation.h"

#include <algorithm>
#include <optional>
#include <stdexcept>

#include "model/collision_pairs.h"
#include "kernels.h"
#include "popup/collision.h"
#include "popup/error.h"
#include "popup/motion.h"
#include "search/worker_pool.h"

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

namespace {

void penalise_collision(EnergyTerms& terms) {
  terms.collision_free = false;
  terms.E += kCollisionPenalty;
  terms.objective += kCollisionPenalty;
}

// A kernel's failure is the evaluation's.
template <typename Launch>
void on_gpu(const Launch& launch) {
  try {
    launch();
  } catch (const std::runtime_error& e) {
    throw Error(std::string("GPU evaluation failed: ") + e.what());
  }
}

// One batch through the stages of EnergyModel::evaluate, in its order: each
// stage carries on with the designs the bounds have not ruled out.
class BatchEvaluation {
 public:
  BatchEvaluation(const EnergyModel& model, cuda::Kernels& kernels, const cuda::Grid& grid, WorkerPool& pool,
                  const std::vector<const Mechanism*>& batch, const std::vector<double>& give_up_at)
      : model_(model), options_(model.options()), kernels_(kernels), grid_(grid), pool_(pool),
        give_up_at_(give_up_at), all_(batch.size()) {
    for (size_t i = 0; i < batch.size(); ++i) all_[i].mechanism = batch[i];
  }

  std::vector<EnergyTerms> run() {
    lay_out_flat_states();
    const Rasters rasters = raster_flat_states();
    add_area_terms_and_describe_outlines(rasters);
    match_shape_contexts();
    sample_motions();
    test_collisions();
    std::vector<EnergyTerms> out;
    out.reserve(all_.size());
    for (Individual& d : all_) out.push_back(d.terms);
    return out;
  }

 private:
  // What the GPU rasters give back: per rastered individual its area and
  // flip counts, and per state its coverage.
  struct Rasters {
    std::vector<long long> counts;
    std::vector<unsigned char> coverage;
  };

  const EnergyModel& model_;
  const EnergyOptions& options_;
  cuda::Kernels& kernels_;
  const cuda::Grid& grid_;
  WorkerPool& pool_;
  const std::vector<double>& give_up_at_;
  std::vector<Individual> all_;
  std::vector<size_t> rastered_;  // the individuals with flat layouts, in order

  static void rule_out(Individual& d) {
    d.terms = EnergyTerms{};
    d.terms.valid = false;
    d.terms.E = d.terms.objective = kInvalidEnergy;
    d.rastered = d.shaped = d.collides_checked = false;
  }

  // Runs stage(d) for each rastered individual on every core; one that throws is ruled out.
  template <typename Stage>
  void for_each_rastered(const Stage& stage) {
    parallel_for(pool_, rastered_.size(), [&](size_t r) { stage(r, all_[rastered_[r]]); },
                 [&](size_t r) { rule_out(all_[rastered_[r]]); });
  }

  // The flat layouts, on the CPU.
  void lay_out_flat_states() {
    parallel_for(pool_, all_.size(), [&](size_t i) {
      Individual& d = all_[i];
      if (!d.mechanism) return rule_out(d);
      d.rastered = model_.flat_layouts(*d.mechanism, d.layouts, d.cell_area, d.terms);
    }, [&](size_t i) { rule_out(all_[i]); });
    for (size_t i = 0; i < all_.size(); ++i)
      if (all_[i].rastered) rastered_.push_back(i);
  }

  // Both rasters and the area and flip counts, on the GPU.
  Rasters raster_flat_states() {
    cuda::RasterBatch batch;
    for (size_t i : rastered_) {
      const Individual& d = all_[i];
      const Mechanism& m = *d.mechanism;
      const std::vector<Pose> end = body_poses(m, 1.0);
      for (size_t p = 0; p < m.patches.size(); ++p) {
        for (int st = 0; st < 2; ++st) {
          for (const Vec2& v : d.layouts[st].polygons[p]) {
            batch.vertices[st].push_back(v.x());
            batch.vertices[st].push_back(v.y());
          }
          batch.vertex_begin[st].push_back(static_cast<int>(batch.vertices[st].size() / 2));
          for (int k = 0; k < 3; ++k) batch.height[st].push_back(d.layouts[st].height[p][k]);
        }
        batch.end_face.push_back(d.layouts[1].face[p]);
        append_pose(batch.end_pose, end[m.patches[p].body]);
      }
      batch.patch_begin.push_back(static_cast<int>(batch.end_face.size()));
    }
    Rasters out;
    on_gpu([&] { kernels_.rasters(batch, out.counts, out.coverage); });
    return out;
  }

  // Ea and Ef, then (where the bound allows) the covered outlines'
  // descriptors, on the CPU.
  void add_area_terms_and_describe_outlines(const Rasters& rasters) {
    const size_t pixels = static_cast<size_t>(grid_.width) * grid_.height;
    for_each_rastered([&](size_t r, Individual& d) {
      AreaCounts area;
      const long long* counted = rasters.counts.data() + r * cuda::kCountsPerIndividual;
      area.redundant[0] = counted[0], area.redundant[1] = counted[1];
      area.unrepresented[0] = counted[2], area.unrepresented[1] = counted[3];
      area.same_side = counted[4];
      model_.add_area_terms(area, d.cell_area, d.terms);
      if (EnergyModel::give_up(d.terms, give_up_at_[rastered_[r]])) return;
      d.shaped = true;
      for (int st = 0; st < 2; ++st) {
        VisibilityRaster view;
        view.width = grid_.width;
        view.height = grid_.height;
        view.mm_per_px = grid_.mm_per_px;
        view.origin_mm = Vec2(grid_.origin_x, grid_.origin_y);
        const unsigned char* covered = rasters.coverage.data() + (2 * r + st) * pixels;
        view.patch.resize(pixels);
        for (size_t p = 0; p < pixels; ++p) view.patch[p] = covered[p] ? 0 : -1;
        d.outlines[st] = model_.describe_covered(view);
      }
    });
  }

  // The shape-context matching, on the GPU.
  void match_shape_contexts() {
    cuda::ShapeBatch shapes;
    std::vector<std::pair<size_t, int>> described;  // individual and state of each outline
    for (size_t i = 0; i < all_.size(); ++i)
      for (int st = 0; st < 2; ++st) {
        const std::optional<ShapeDescriptor>& outline = all_[i].outlines[st];
        if (!all_[i].shaped || !outline) continue;
        described.emplace_back(i, st);
        shapes.state.push_back(st);
        shapes.nonzero_offset.push_back(shapes.nonzero_offset.back() + static_cast<int>(outline->nonzero_bins.size()));
      }
    const size_t rows = static_cast<size_t>(options_.shape_context.samples);
    shapes.nonzero_begin.resize(described.size() * (rows + 1));
    shapes.nonzero_bins.resize(static_cast<size_t>(shapes.nonzero_offset.back()));
    shapes.nonzero_values.resize(shapes.nonzero_bins.size());
    parallel_for(pool_, described.size(), [&](size_t k) {
      const ShapeDescriptor& outline = *all_[described[k].first].outlines[described[k].second];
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
    on_gpu([&] { kernels_.shape_costs(shapes, shape_costs); });
    for (size_t k = 0; k < described.size(); ++k)
      all_[described[k].first].shape_cost[described[k].second] = shape_costs[k];
  }

  // Where the bound allows, the shape term, then the sampled motion and
  // the triangle pairs to test, on the CPU.
  void sample_motions() {
    const CollisionOptions& collision = options_.collision;
    const MotionOptions sampling = collision_sampling(collision);
    for_each_rastered([&](size_t r, Individual& d) {
      if (!d.shaped) return;
      // As add_shape_term: the second state counts only if the first leaves E within the bound.
      const double bound = give_up_at_[rastered_[r]];
      model_.set_shape_term(0.0 + d.shape_cost[0], d.terms);
      if (EnergyModel::give_up(d.terms, bound)) return;
      model_.set_shape_term(0.0 + d.shape_cost[0] + d.shape_cost[1], d.terms);
      if (EnergyModel::give_up(d.terms, bound)) return;
      d.terms.collision_free = true;
      if (!options_.check_collisions) return;
      double largest_step = 0.0;
      std::vector<std::vector<Pose>> poses;  // at every sample
      adaptive_samples(*d.mechanism, sampling, &largest_step, &poses);
      if (collision.require_step_bound && largest_step > collision.max_step_mm) return penalise_collision(d.terms);
      // The flat states themselves are contacts, not crossings.
      for (size_t k = 1; k + 1 < poses.size(); ++k)
        for (const Pose& pose : poses[k]) append_pose(d.poses, pose);
      d.samples = poses.size() > 2 ? static_cast<int>(poses.size()) - 2 : 0;
      pack_triangle_pairs(d);
    });
  }

  // The patches' triangles and the pairs of them to test; one with more
  // triangles than the kernel's 16-bit indices reach is tested here.
  void pack_triangle_pairs(Individual& d) const {
    const Mechanism& m = *d.mechanism;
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
      if (!find_collisions(m, options_.collision).collision_free) penalise_collision(d.terms);
      return;
    }
    for (const auto& [a, b] : pairs_that_may_not_touch(m))
      for (int ta = first_triangle[a]; ta < first_triangle[a + 1]; ++ta)
        for (int tb = first_triangle[b]; tb < first_triangle[b + 1]; ++tb)
          d.tasks.push_back(static_cast<unsigned>(ta) << 16 | static_cast<unsigned>(tb));
    d.collides_checked = true;
  }

  // Collisions over the motion, on the GPU: the pieces laid end to end
  // (offsets first, then the copies on every core).
  void test_collisions() {
    cuda::CollisionBatch motion;
    motion.tolerance_mm = options_.collision.tolerance_mm;
    motion.ground_collision = options_.collision.ground_collision;
    std::vector<size_t> checked;
    struct Offsets {
      size_t poses, patches, vertices, triangles, tasks;
    };
    std::vector<Offsets> offsets;
    Offsets total{0, 0, 0, 0, 0};
    for (size_t i = 0; i < all_.size(); ++i) {
      const Individual& d = all_[i];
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
    parallel_for(pool_, checked.size(), [&](size_t c) {
      const Individual& d = all_[checked[c]];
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
    on_gpu([&] { kernels_.collisions(motion, hits); });
    for (size_t c = 0; c < checked.size(); ++c)
      if (hits[c]) penalise_collision(all_[checked[c]].terms);
  }
};

}  // namespace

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
  if (!impl_->pool || impl_->pool->threads() != std::max(1u, threads))
    impl_->pool = std::make_unique<WorkerPool>(std::max(1u, threads));
  return BatchEvaluation(impl_->model, impl_->kernels, impl_->grid, *impl_->pool, batch, give_up_at).run();
}

}  // namespace popup
