// The optimiser: option checks, determinism, progress and cancellation,
// ranked alternatives, and the encoding it searches.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>

#include "popup/error.h"
#include "popup/solver.h"
#include "search/fast_growth.h"
#include "search/search_evaluator.h"
#include "support.h"

namespace popup {
namespace {

// Small pictures keep the searches short: a disk and a triangle, 96 px.
struct Pictures {
  Pattern disk, triangle;
  Pictures() {
    cv::Mat a(96, 96, CV_8UC4, cv::Scalar(0, 0, 0, 0)), b = a.clone();
    cv::circle(a, {48, 48}, 38, cv::Scalar(30, 60, 220, 255), cv::FILLED);
    const std::vector<cv::Point> tri{{10, 86}, {86, 86}, {48, 14}};
    cv::fillConvexPoly(b, tri, cv::Scalar(200, 120, 20, 255));
    const std::string pa = testing::temp_path("disk.png"), pb = testing::temp_path("triangle.png");
    cv::imwrite(pa, a);
    cv::imwrite(pb, b);
    disk = load_pattern(pa);
    triangle = load_pattern(pb);
    place_on_page(disk, triangle, PageOptions{});
  }
};

const Pictures& pictures() {
  static const Pictures p;
  return p;
}

SolveOptions quick() {
  SolveOptions o;
  o.max_mechanisms = 2;
  o.max_extended = 2;
  o.fast.root_generations = 6;
  o.fast.screen_samples = 3;
  o.fast.refine_candidates = 1;
  o.fast.evaluation_budget = 1500;
  o.search_raster_mm = 3.0;
  o.final_raster_mm = 2.0;
  o.final_collision_step_mm = 1.0;
  o.threads = 1;
  return o;
}

void expect_rejected(const SolveOptions& o, const std::string& fragment) {
  const std::string message = testing::error_message([&] { o.validate(); });
  EXPECT_NE(message.find(fragment), std::string::npos) << "wanted: " << fragment << "\ngot: " << message;
}

TEST(Solver, OptionsAreValidated) {
  SolveOptions o;
  EXPECT_NO_THROW(o.validate());
  o.max_mechanisms = 0;
  expect_rejected(o, "Max Mechanisms must be from 1 to 5");
  o = SolveOptions{};
  o.max_mechanisms = 6;
  expect_rejected(o, "Max Mechanisms");
  o = SolveOptions{};
  o.max_extended = 13;
  expect_rejected(o, "Max Extended Patches must be from 0 to 12");
  o = SolveOptions{};
  o.alternatives = 0;
  expect_rejected(o, "Ranked Designs must be from 1 to 20");
  o = SolveOptions{};
  o.time_limit_s = -1;
  expect_rejected(o, "Time Limit (s) must be from 0");
  // The strategies' own options.
  o = SolveOptions{};
  o.fast.polish_step = 0;
  expect_rejected(o, "polish step");
  o = SolveOptions{};
  o.fast.screen_samples = 0;
  expect_rejected(o, "screen samples");
  o = SolveOptions{};
  o.ga.mutation_step = 2;
  expect_rejected(o, "mutation step");
  o = SolveOptions{};
  o.search_collision_max_samples = o.search_collision_min_samples - 1;
  expect_rejected(o, "most collision samples");
  EXPECT_THROW(preset_from_string("slow"), Error);
  EXPECT_EQ(preset_from_string("paper"), Preset::Paper);
}

// The fast preset's growths take the placements in turn: the target picture
// where it was given, then moved the shift either way along each axis, then
// along three diagonals; the paper preset and a shift of 0 keep it in place.
TEST(Solver, TheTargetPictureIsShiftedAlongEachAxisThenAcross) {
  SolveOptions o;
  o.target_shift_mm = 4.0;
  const std::vector<Vec2> shifts = target_shifts(o);
  ASSERT_EQ(shifts.size(), 8u);
  EXPECT_EQ(shifts[0], Vec2::Zero());
  for (size_t i = 0; i < shifts.size(); ++i) {
    for (int k = 0; k < 2; ++k) EXPECT_TRUE(shifts[i][k] == 0.0 || std::abs(shifts[i][k]) == 4.0) << shifts[i];
    EXPECT_EQ(i >= 1 && i <= 4, (shifts[i].array() != 0.0).count() == 1) << i;  // along an axis
    for (size_t j = 0; j < i; ++j) EXPECT_NE(shifts[i], shifts[j]);
  }
  o.fast.restarts = 3;
  EXPECT_EQ(target_shifts(o), std::vector<Vec2>(shifts.begin(), shifts.begin() + 3));
  o.target_shift_mm = 0.0;
  EXPECT_EQ(target_shifts(o), std::vector<Vec2>{Vec2::Zero()});
  o.target_shift_mm = 4.0;
  o.preset = Preset::Paper;
  EXPECT_EQ(target_shifts(o), std::vector<Vec2>{Vec2::Zero()});
  o = SolveOptions{};
  o.target_shift_mm = 10.5;
  expect_rejected(o, "Target Shift (mm) must be from 0 to 10");
}

TEST(Solver, SameSeedSameDesignWhateverTheThreads) {
  SolveOptions one = quick();
  SolveOptions two = quick();
  two.threads = 2;
  const SolveResult a = solve(pictures().disk, pictures().triangle, one);
  const SolveResult b = solve(pictures().disk, pictures().triangle, two);
  ASSERT_FALSE(a.solutions.empty());
  ASSERT_EQ(a.solutions.size(), b.solutions.size());
  EXPECT_EQ(a.stats.evaluations, b.stats.evaluations);
  for (size_t i = 0; i < a.solutions.size(); ++i) {
    EXPECT_EQ(a.solutions[i].configuration.describe(), b.solutions[i].configuration.describe());
    EXPECT_EQ(a.solutions[i].tree.encode(), b.solutions[i].tree.encode());
    EXPECT_DOUBLE_EQ(a.solutions[i].energy.E, b.solutions[i].energy.E);
  }
  SolveOptions other = quick();
  other.seed = 7;
  const SolveResult c = solve(pictures().disk, pictures().triangle, other);
  ASSERT_FALSE(c.solutions.empty());
  EXPECT_NE(a.solutions[0].tree.encode(), c.solutions[0].tree.encode());
}

TEST(Solver, ReportsRankedCollisionFreeDesignsWithTheirRealEnergy) {
  SolveOptions o = quick();
  o.alternatives = 3;
  const SolveResult r = solve(pictures().disk, pictures().triangle, o);
  ASSERT_GE(r.solutions.size(), 2u);
  EXPECT_LE(r.solutions.size(), 3u);
  for (size_t i = 0; i < r.solutions.size(); ++i) {
    const Solution& s = r.solutions[i];
    EXPECT_TRUE(s.energy.collision_free);
    EXPECT_TRUE(s.energy.complete);
    EXPECT_LE(s.configuration.mechanism_count(), o.max_mechanisms);
    EXPECT_LE(s.configuration.extended_count(), o.max_extended);
    if (i > 0) {
      // Ranked by what the fast preset searches by (its objective), not by the paper's E beside it.
      EXPECT_LE(r.solutions[i - 1].energy.objective, s.energy.objective);
      EXPECT_NE(r.solutions[i - 1].tree.encode(), s.tree.encode());
    }
    // The energy reported is the design's own, recomputed from scratch
    // with the target picture where the design's placement put it.
    const std::vector<Vec2> shifts = target_shifts(o);
    EXPECT_TRUE(std::find(shifts.begin(), shifts.end(), s.target_shift_mm) != shifts.end()) << s.target_shift_mm;
    Pattern target = pictures().triangle;
    target.placement.origin_mm += s.target_shift_mm;
    EnergyOptions e;
    e.raster_mm = o.final_raster_mm;
    e.collision.max_step_mm = o.final_collision_step_mm;
    const EnergyTerms again = EnergyModel(pictures().disk, target, e).evaluate(build_mechanism(s.tree));
    EXPECT_NEAR(again.E, s.energy.E, 1e-12);
  }
}

TEST(Solver, RestartsGrowTreesOfTheirOwnOnBudgetsOfTheirOwn) {
  SolveOptions once = quick();
  once.fast.restarts = 1;
  SolveOptions twice = quick();
  twice.fast.restarts = 2;
  // On seed 1 both growths happen to take the same path through this small
  // space; with the target kept in place, trees met on the second growth's
  // placement count only where they are new.
  once.seed = twice.seed = 2;
  once.target_shift_mm = twice.target_shift_mm = 0.0;
  const SolveResult a = solve(pictures().disk, pictures().triangle, once);
  std::vector<double> fractions;
  const SolveResult b = solve(pictures().disk, pictures().triangle, twice, [&](const Progress& p) {
    fractions.push_back(p.fraction);
    return true;
  });
  ASSERT_FALSE(a.solutions.empty());
  ASSERT_FALSE(b.solutions.empty());
  EXPECT_GE(a.stats.evaluations, once.fast.evaluation_budget);
  EXPECT_LT(a.stats.evaluations, 2 * once.fast.evaluation_budget);
  EXPECT_GE(b.stats.evaluations, 2 * twice.fast.evaluation_budget);
  // The second growth starts from a root of its own: it tries trees the first did not.
  EXPECT_GT(b.stats.configurations, a.stats.configurations);
  // The progress shown is of both growths together.
  ASSERT_GE(fractions.size(), 4u);
  EXPECT_LT(fractions[fractions.size() / 3], 0.6);
  EXPECT_GE(fractions.back(), 0.9);
  EXPECT_LE(*std::max_element(fractions.begin(), fractions.end()), 1.0);
}

// The fast preset's strategy on its own, as solve runs it (an energy model
// per placement of the target picture), so that a test can look at what it
// puts forward.
struct FastSearch {
  SolveOptions options;
  std::vector<std::unique_ptr<EnergyModel>> models;
  SearchSpace space;
  explicit FastSearch(const SolveOptions& o)
      : options(o), space(search_space(pictures().disk, pictures().triangle, o)) {
    for (const Vec2& shift : target_shifts(o)) {
      Pattern target = pictures().triangle;
      target.placement.origin_mm += shift;
      models.push_back(std::make_unique<EnergyModel>(pictures().disk, target, search_energy_options(o)));
    }
  }
  Evaluator evaluator(const ProgressCallback& progress = {}) const {
    EvaluatorOptions e;
    e.build.constraint_samples = options.search_constraint_samples;
    std::vector<const EnergyModel*> placed;
    for (const auto& m : models) placed.push_back(m.get());
    return Evaluator(placed, space, e, progress, std::chrono::steady_clock::now());
  }
  void run(Evaluator& evaluator) const {
    FastGrowth(evaluator, options.fast, options.max_mechanisms, options.max_extended, options.alternatives,
               options.seed)
        .run();
  }
};

// The alternatives are designs of their own: other growths' trees, not the
// winning tree with its last node swapped (what the archive's next best are).
TEST(Solver, TheDesignsReportedAreTheGrowthsTreesBestFirst) {
  SolveOptions o = quick();
  o.fast.restarts = 4;
  o.fast.refine_candidates = 3;  // the last growth step leaves close neighbours in the archive
  o.alternatives = 3;
  o.seed = 2;
  const FastSearch search(o);
  Evaluator evaluator = search.evaluator();
  search.run(evaluator);
  const SearchSpace& space = search.space;
  const std::vector<Candidate>& grown = evaluator.finalists();
  ASSERT_EQ(grown.size(), 4u);
  for (size_t i = 1; i < grown.size(); ++i) EXPECT_FALSE(grown[i].score < grown[i - 1].score);
  // Each growth scored on a placement of the target picture of its own.
  std::vector<int> placements;
  for (const Candidate& c : grown) placements.push_back(c.configuration.placement);
  std::sort(placements.begin(), placements.end());
  EXPECT_EQ(placements, (std::vector<int>{0, 1, 2, 3}));
  // Each finalist is its growth's own, not one tree's neighbours: no two share a root.
  for (size_t i = 0; i < grown.size(); ++i)
    for (size_t j = 0; j < i; ++j) {
      const std::vector<double> a = decode(grown[i].configuration, grown[i].genes, space).nodes[0].parameters;
      const std::vector<double> b = decode(grown[j].configuration, grown[j].genes, space).nodes[0].parameters;
      EXPECT_NE(a, b) << i << " " << j;
    }
  // solve reports those growths' trees, whatever the archive's next best.
  const SolveResult r = solve(pictures().disk, pictures().triangle, o);
  ASSERT_EQ(r.solutions.size(), 3u);
  for (const Solution& s : r.solutions) {
    const bool grown_here = std::any_of(grown.begin(), grown.end(), [&](const Candidate& c) {
      return decode(c.configuration, c.genes, space).encode() == s.tree.encode();
    });
    EXPECT_TRUE(grown_here) << s.configuration.describe();
  }
}

// A search stopped in mid-growth puts forward the best design it met, first,
// beside the growths it finished.
TEST(Solver, AStoppedGrowthPutsForwardTheBestDesignMet) {
  SolveOptions o = quick();
  o.fast.restarts = 3;
  const FastSearch search(o);
  int reports = 0;
  Evaluator whole = search.evaluator([&](const Progress&) { return ++reports > 0; });
  search.run(whole);
  // Stops in the last growth, which here meets a better design than the first two.
  for (const int stop_at : {reports * 3 / 4, reports * 4 / 5, reports * 5 / 6}) {
    int calls = 0;
    Evaluator cut = search.evaluator([&](const Progress&) { return ++calls < stop_at; });
    EXPECT_THROW(search.run(cut), SearchStopped);
    ASSERT_FALSE(cut.finalists().empty()) << stop_at;
    EXPECT_EQ(cut.finalists().front().genes, cut.best().genes) << stop_at;
  }
}

TEST(Solver, ProgressIsReportedAndCancellationKeepsTheBestSoFar) {
  SolveOptions o = quick();
  std::vector<Progress> seen;
  const SolveResult all = solve(pictures().disk, pictures().triangle, o, [&](const Progress& p) {
    seen.push_back(p);
    return true;
  });
  ASSERT_GE(seen.size(), 10u);
  for (size_t i = 1; i < seen.size(); ++i) {
    EXPECT_GE(seen[i].evaluations, seen[i - 1].evaluations);
    EXPECT_LE(seen[i].best_energy, seen[i - 1].best_energy);
    EXPECT_GE(seen[i].fraction, seen[i - 1].fraction);
    EXPECT_GE(seen[i].fraction, 0.0);
    EXPECT_LE(seen[i].fraction, 1.0);
  }
  EXPECT_FALSE(all.stats.cancelled);
  int calls = 0;
  const SolveResult cut = solve(pictures().disk, pictures().triangle, o, [&](const Progress&) { return ++calls < 4; });
  EXPECT_TRUE(cut.stats.cancelled);
  EXPECT_EQ(calls, 4);
  EXPECT_LT(cut.stats.evaluations, all.stats.evaluations);
  EXPECT_FALSE(cut.solutions.empty());
}

TEST(Solver, PaperPresetRunsThePublishedGeneticAlgorithm) {
  SolveOptions o = quick();
  o.preset = Preset::Paper;
  o.ga.runs = 2;
  o.ga.generations = 3;
  o.ga.population = 24;
  o.max_mechanisms = 1;
  o.max_extended = 1;
  const SolveResult r = solve(pictures().disk, pictures().triangle, o);
  // Roots first, then every one-node larger tree: each gets runs x generations x population,
  // the copies of a genome already evaluated scored from it.
  EXPECT_EQ((r.stats.evaluations + r.stats.repeats) % (2 * 3 * 24), 0);
  EXPECT_GT(r.stats.repeats, 0);
  EXPECT_GE(r.stats.configurations, 2);
  ASSERT_FALSE(r.solutions.empty());
  EXPECT_TRUE(r.solutions.front().energy.collision_free);
  for (const Solution& s : r.solutions) EXPECT_EQ(s.target_shift_mm, Vec2::Zero());  // the published search's pictures stay put
  // Deterministic too (the good-vertex freezing included), whatever the threads.
  o.threads = o.threads == 1 ? 2 : 1;
  const SolveResult again = solve(pictures().disk, pictures().triangle, o);
  EXPECT_EQ(again.stats.evaluations, r.stats.evaluations);
  ASSERT_EQ(again.solutions.size(), r.solutions.size());
  for (size_t i = 0; i < r.solutions.size(); ++i) {
    EXPECT_EQ(again.solutions[i].tree.encode(), r.solutions[i].tree.encode());
    EXPECT_DOUBLE_EQ(again.solutions[i].energy.E, r.solutions[i].energy.E);
  }
}

TEST(SearchSpace, RandomGenesMostlyDecodeIntoValidDesigns) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  SearchSpace space;
  space.size_mm = 150.0;
  for (NodeType root : {NodeType::PM, NodeType::VM}) {
    Configuration c;
    c.nodes.push_back(NodeSpec{root, -1, LinkageKind::Root, 0, 0, 0, false, 0});
    c.nodes.push_back(NodeSpec{NodeType::EP, 0, LinkageKind::Extended, 0, 3, 0, false, 6});
    EXPECT_EQ(c.gene_count(), root == NodeType::PM ? 24 : 25);
    int valid = 0;
    for (int i = 0; i < 200; ++i) {
      std::vector<double> genes(static_cast<size_t>(c.gene_count()));
      for (double& g : genes) g = u(rng);
      try {
        const LinkageTree tree = decode(c, genes, space);  // throws when the root is invalid
        EXPECT_EQ(tree.parameter_count(), c.gene_count());
        build_mechanism(tree);
        ++valid;
      } catch (const Error&) {
      }
    }
    EXPECT_GT(valid, 60) << to_string(root);
  }
}

// An EP aimed by a gain reaches out where the gain pays and stays small
// where it costs: measured on the decoded patch, as the share of its area on
// each side of a line through its host's middle.
TEST(SearchSpace, AimedExtendedPatchesReachWhereTheGainPays) {
  SearchSpace space;
  space.size_mm = 150.0;
  Configuration c;
  c.nodes.push_back(NodeSpec{NodeType::PM, -1, LinkageKind::Root, 0, 0, 0, false, 0});
  // A PM across the page's middle, each hinge from 0.2 to 0.8 of its range.
  std::vector<double> root{0.1, 0.5, 0.5, 0.5};
  for (int k = 0; k < 4; ++k) root.insert(root.end(), {0.2, 0.8});
  const Mechanism layout = build_mechanism(decode(c, root, space));
  const NodeSpec ep{NodeType::EP, 0, LinkageKind::Extended, 0, 1, 0, false, 6};
  c.nodes.push_back(ep);
  auto decoded = [&](const std::function<double(const Vec2&)>& gain) {
    std::vector<double> genes = root;
    const std::vector<double> aimed = aimed_extended_genes(ep, layout, space, gain);
    EXPECT_EQ(static_cast<int>(aimed.size()), gene_count(ep));
    genes.insert(genes.end(), aimed.begin(), aimed.end());
    const Mechanism m = build_mechanism(decode(c, genes, space));
    for (const Patch& p : m.patches)
      if (p.role == PatchRole::Extended) return p.polygon;
    ADD_FAILURE() << "no extended patch";
    return Polygon2{};
  };
  const double smallest = std::abs(signed_area(decoded([](const Vec2&) { return -1.0; })));
  const Polygon2 whole = decoded([](const Vec2&) { return 1.0; });
  EXPECT_GT(std::abs(signed_area(whole)), 10.0 * smallest);
  // Pays only right of the vertical line through the widest EP's centre.
  const double middle = centroid(whole).x();
  const Polygon2 right = decoded([&](const Vec2& p) { return p.x() > middle ? 1.0 : -1.0; });
  double box[4] = {1e300, 1e300, -1e300, -1e300};
  for (const Vec2& v : right)
    box[0] = std::min(box[0], v.x()), box[1] = std::min(box[1], v.y()), box[2] = std::max(box[2], v.x()),
    box[3] = std::max(box[3], v.y());
  long on_right = 0, on_left = 0;
  for (double x = box[0]; x <= box[2]; x += 0.25)
    for (double y = box[1]; y <= box[3]; y += 0.25)
      if (contains(right, Vec2(x, y))) ++(x > middle ? on_right : on_left);
  EXPECT_GT(on_right, 4 * on_left);
}

// An EP on the ground lies on the page and reaches past the ground's hinge
// lines, as far as the space's ground reach; one on a rocker stays between
// its hinge lines.
TEST(SearchSpace, PaperOnThePageReachesPastTheGroundsHinges) {
  Configuration c;
  c.nodes.push_back(NodeSpec{NodeType::PM, -1, LinkageKind::Root, 0, 0, 0, false, 0});
  std::vector<double> genes{0.1, 0.5, 0.5, 0.5};
  for (int k = 0; k < 4; ++k) genes.insert(genes.end(), {0.2, 0.8});
  // Node 1 on T1 (the ground), node 2 on T2.
  for (int host : {1, 2}) c.nodes.push_back(NodeSpec{NodeType::EP, 0, LinkageKind::Extended, 0, host, 0, false, 6});
  genes.resize(static_cast<size_t>(c.gene_count()), 1.0);  // every vertex as far out as it goes
  // How far each EP reaches beyond the strip between its host's hinge lines.
  auto past_hinges = [&](const SearchSpace& space, int node) {
    const Mechanism m = build_mechanism(decode(c, genes, space));
    const Patch& ep = testing::patch_of(m, node, 0);
    const Patch& on = m.patches[static_cast<size_t>(ep.glued_to)];
    double farthest = 0.0;
    for (const Hinge& h : m.hinges) {
      if (h.node != 0 || (h.patches[0] != on.id && h.patches[1] != on.id)) continue;
      const Line2 line{h.line[0], (h.line[1] - h.line[0]).normalized()};
      const double side = line.signed_distance(centroid(on.polygon)) > 0 ? 1.0 : -1.0;
      for (const Vec2& v : ep.polygon) farthest = std::max(farthest, -side * line.signed_distance(v));
    }
    return farthest;
  };
  SearchSpace space;
  space.size_mm = 150.0;
  EXPECT_GT(past_hinges(space, 1), 30.0);
  EXPECT_LT(past_hinges(space, 2), 1e-6);
  space.ground_reach = 0.0;  // the ground's own strip, like any patch
  EXPECT_LT(past_hinges(space, 1), 1e-6);
}

TEST(SearchSpace, ExpansionsRespectTheLimitsAndTheLinkageRules) {
  Configuration c;
  c.nodes.push_back(NodeSpec{NodeType::PM, -1, LinkageKind::Root, 0, 0, 0, false, 0});
  const std::vector<Configuration> next = expansions(c, 5, 12);
  int eps = 0, slides = 0, children = 0;
  for (const Configuration& e : next) {
    const NodeSpec& n = e.nodes.back();
    eps += n.type == NodeType::EP;
    slides += n.type == NodeType::SM;
    if (n.type == NodeType::PM || n.type == NodeType::VM) {
      ++children;
      const bool folded = n.parent_hinge == 1 || n.parent_hinge == 3;
      EXPECT_EQ(folded, n.linkage != LinkageKind::Opposite) << e.describe();
    }
  }
  EXPECT_EQ(eps, 4);
  EXPECT_EQ(slides, 12);
  EXPECT_GT(children, 0);
  EXPECT_TRUE(expansions(c, 1, 0).empty());
  for (const Configuration& e : expansions(c, 1, 12)) EXPECT_EQ(e.nodes.back().type, NodeType::EP);
}

}  // namespace
}  // namespace popup
