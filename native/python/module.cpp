// The Python binding: a thin layer over the solver for the Blender add-on
// and the tests. Designs cross it as JSON text (the design file contract);
// popup::Error becomes popup_native.PopupError, once, here.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "popup/collision.h"
#include "popup/degrees_of_freedom.h"
#include "popup/design_file.h"
#include "popup/error.h"
#include "popup/invariants.h"
#include "popup/pattern.h"
#include "popup/solver.h"

namespace py = pybind11;
using nlohmann::json;

namespace {

popup::Design parse(const std::string& design_json, popup::Derived derived = popup::Derived::Verify) {
  json j;
  try {
    j = json::parse(design_json);
  } catch (const json::parse_error& e) {
    throw popup::Error(std::string("design: not valid JSON (") + e.what() + ")");
  }
  return popup::design_from_json(j, "design", derived);
}

std::string simulate(const std::string& design_json, int samples, double max_step_mm) {
  if (samples < 64) throw popup::Error("samples must be at least 64");
  if (!(max_step_mm > 0)) throw popup::Error("max_step_mm must be positive");
  popup::Design design = parse(design_json, popup::Derived::Recompute);
  popup::MotionOptions options;
  options.min_samples = samples;
  options.max_step_mm = max_step_mm;
  {
    py::gil_scoped_release release;
    popup::simulate(design, options);
  }
  return popup::to_json(design).dump();
}

std::string check(const std::string& design_json, py::object ground_collision, double max_step_mm) {
  const popup::Design design = parse(design_json);
  popup::CollisionOptions collision;
  collision.ground_collision =
      ground_collision.is_none() ? design.ground_collision() : ground_collision.cast<bool>();
  if (!(max_step_mm > 0)) throw popup::Error("max_step_mm must be positive");
  collision.max_step_mm = max_step_mm;
  json out;
  {
    py::gil_scoped_release release;
    const popup::Mechanism& m = design.mechanism;
    const popup::DegreesOfFreedom dof = popup::degrees_of_freedom(m);
    const popup::InvariantReport inv = popup::check_invariants(m, popup::sample_motion(m));
    const popup::CollisionReport report = popup::find_collisions(m, collision);
    json collisions = json::array();
    for (const popup::Collision& c : report.collisions)
      collisions.push_back({{"patches", {c.patches[0], c.patches[1] < 0 ? json(nullptr) : json(c.patches[1])}},
                            {"first_t", c.first_t},
                            {"last_t", c.last_t}});
    out = {{"degrees_of_freedom", dof.value()},
           {"invariants",
            {{"max_rigidity_error", inv.max_rigidity_error},
             {"max_hinge_gap_mm", inv.max_hinge_gap_mm},
             {"max_flatness_mm", inv.max_flatness_mm},
             {"max_hinge_turn_error", inv.max_hinge_turn_error},
             {"failures", inv.failures}}},
           {"collision_free", report.collision_free},
           {"collisions", collisions},
           {"collision_samples", report.samples},
           {"ok", dof.value() == 1 && inv.ok() && report.collision_free}};
  }
  return out.dump();
}

py::dict load_pattern(const std::string& path) {
  const popup::Pattern p = popup::load_pattern(path);
  auto polygon = [](const popup::Polygon2& poly) {
    py::list out;
    for (const popup::Vec2& v : poly) out.append(py::make_tuple(v.x(), v.y()));
    return out;
  };
  py::list holes;
  for (const popup::Polygon2& h : p.holes_px) holes.append(polygon(h));
  py::dict d;
  d["path"] = p.path;
  d["width"] = p.width_px();
  d["height"] = p.height_px();
  d["shape_source"] = p.shape_source == popup::ShapeSource::Alpha ? "alpha" : "background";
  d["outline_px"] = polygon(p.outline_px);
  d["holes_px"] = holes;
  d["dropped_components"] = p.dropped_components;
  d["shape_pixels"] = static_cast<double>(cv::countNonZero(p.mask)) / (p.analysis_scale * p.analysis_scale);
  return d;
}

// Solves with the GIL released; `progress(fraction, best_energy)` is called
// with it held and may return False to cancel.
std::string solve(const std::string& source_path, const std::string& target_path, const std::string& preset,
                  std::uint64_t seed, int max_mechanisms, int max_extended, bool ground_collision, double page_width,
                  double page_height, int threads, double time_limit, int alternatives, py::object progress,
                  const std::string& device) {
  popup::SolveOptions options;
  options.preset = popup::preset_from_string(preset);
  options.seed = seed;
  options.max_mechanisms = max_mechanisms;
  options.max_extended = max_extended;
  options.ground_collision = ground_collision;
  options.threads = threads;
  options.time_limit_s = time_limit;
  options.alternatives = alternatives;
  options.device = popup::device_from_string(device);
  options.validate();
  popup::PageOptions page;
  page.width_mm = page_width;
  page.height_mm = page_height;
  popup::Pattern source = popup::load_pattern(source_path);
  popup::Pattern target = popup::load_pattern(target_path);
  popup::place_on_page(source, target, page);
  popup::SolveResult result;
  {
    py::gil_scoped_release release;
    result = popup::solve(source, target, options, [&](const popup::Progress& p) {
      if (progress.is_none()) return true;
      py::gil_scoped_acquire acquire;
      const py::object keep_going = progress(p.fraction, p.best_energy);
      return keep_going.is_none() || keep_going.cast<bool>();
    });
  }
  if (result.solutions.empty()) throw popup::Error("no valid design found for these pictures");
  popup::Design design;
  design.page_width_mm = page.width_mm;
  design.page_height_mm = page.height_mm;
  design.source = popup::PatternReference{source_path, source.bounds_mm()};
  design.target = popup::PatternReference{target_path, target.bounds_mm()};
  design.options = {{"preset", preset}, {"seed", seed}, {"max_mechanisms", max_mechanisms},
                    {"max_extended", max_extended}, {"ground_collision", ground_collision}};
  design.tree = result.solutions.front().tree;
  {
    py::gil_scoped_release release;
    popup::simulate(design);
  }
  design.energy = result.solutions.front().energy;
  for (size_t i = 1; i < result.solutions.size(); ++i)
    design.alternatives.push_back({{"energy", popup::energy_to_json(result.solutions[i].energy)},
                                   {"configuration", result.solutions[i].configuration.describe()},
                                   {"linkage_tree", popup::tree_to_json(result.solutions[i].tree)}});
  design.solve = {{"preset", preset},
                  {"configuration", result.solutions.front().configuration.describe()},
                  {"evaluations", result.stats.evaluations},
                  {"seconds", result.stats.seconds},
                  {"device", popup::to_string(result.stats.device)},
                  {"cancelled", result.stats.cancelled},
                  {"timed_out", result.stats.timed_out}};
  return popup::to_json(design).dump();
}

}  // namespace

PYBIND11_MODULE(_popup_native, m) {
  m.doc() = "popup-book solver: transforming pop-up mechanisms (designs as JSON text)";
  static py::exception<popup::Error> error(m, "PopupError");
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const popup::Error& e) {
      error(e.what());
    }
  });
  m.def("read_design", [](const std::string& path) { return popup::to_json(popup::read_design(path)).dump(); },
        py::arg("path"), "Reads and validates a design file; returns it as JSON text.");
  m.def("validate_design", [](const std::string& text) { return popup::to_json(parse(text)).dump(); },
        py::arg("design_json"), "Validates design JSON text; returns it with its geometry rebuilt.");
  m.def("simulate", &simulate, py::arg("design_json"), py::arg("samples") = 64, py::arg("max_step_mm") = 1.0,
        "Rebuilds the geometry from the linkage tree and samples the motion; returns design JSON text.");
  m.def("check", &check, py::arg("design_json"), py::arg("ground_collision") = py::none(),
        py::arg("max_step_mm") = 0.1, "Degrees of freedom, kinematic invariants and collisions, as JSON text.");
  m.def("solve", &solve, py::arg("source"), py::arg("target"), py::arg("preset") = "fast", py::arg("seed") = 1,
        py::arg("max_mechanisms") = 5, py::arg("max_extended") = 12, py::arg("ground_collision") = false,
        py::arg("page_width") = 210.0, py::arg("page_height") = 210.0, py::arg("threads") = 0,
        py::arg("time_limit") = 0.0, py::arg("alternatives") = 3, py::arg("progress") = py::none(),
        py::arg("device") = "auto",
        "Designs a pop-up from two pictures; returns the design JSON text (best first, alternatives inside).");
  m.def("load_pattern", &load_pattern, py::arg("path"), "Loads a picture and returns its shape analysis.");
}
