// The Python binding: a thin layer over the solver for the Blender add-on
// and the tests. Designs cross it as JSON text (the design file contract);
// popup::Error becomes popup_native.PopupError, once, here.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "popup/blueprint_writer.h"
#include "popup/design_check.h"
#include "popup/design_file.h"
#include "popup/design_from_pictures.h"
#include "popup/design_painting.h"
#include "popup/error.h"
#include "popup/invariants.h"
#include "popup/motion.h"
#include "popup/option_table.h"
#include "popup/pattern.h"
#include "popup/solver.h"

namespace py = pybind11;
using nlohmann::json;

namespace {

popup::Design parse(const std::string& design_json, popup::Derived derived = popup::Derived::Verify) {
  return popup::design_from_json(popup::parse_design_text(design_json, "design"), "design", derived);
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
  popup::DesignCheckOptions options;
  if (!ground_collision.is_none()) options.ground_collision = ground_collision.cast<bool>();
  if (!(max_step_mm > 0)) throw popup::Error("max_step_mm must be positive");
  options.collision.max_step_mm = max_step_mm;
  json out;
  {
    py::gil_scoped_release release;
    const popup::DesignCheck check = popup::check_design(design, options);
    const popup::InvariantReport& inv = check.invariants;
    json collisions = json::array();
    for (const popup::Collision& c : check.collisions.collisions)
      collisions.push_back({{"patches", {c.patches[0], c.patches[1] < 0 ? json(nullptr) : json(c.patches[1])}},
                            {"first_t", c.first_t},
                            {"last_t", c.last_t}});
    out = {{"degrees_of_freedom", check.degrees_of_freedom.value()},
           {"invariants",
            {{"max_rigidity_error", inv.max_rigidity_error},
             {"max_hinge_gap_mm", inv.max_hinge_gap_mm},
             {"max_flatness_mm", inv.max_flatness_mm},
             {"max_hinge_turn_error", inv.max_hinge_turn_error},
             {"max_vm_angle_error", inv.max_vm_angle_error},
             {"max_slide_line_error", inv.max_slide_line_error},
             {"failures", inv.failures}}},
           {"ground_collision", check.ground_collision},
           {"collision_free", check.collisions.collision_free},
           {"collisions", collisions},
           {"collision_samples", check.collisions.samples},
           {"failures", check.failures},
           {"ok", check.ok()}};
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
  auto polygons = [&](const std::vector<popup::Polygon2>& list) {
    py::list out;
    for (const popup::Polygon2& poly : list) out.append(polygon(poly));
    return out;
  };
  py::list other_parts;
  for (const popup::ShapePart& part : p.other_parts_px) {
    py::dict d;
    d["outline_px"] = polygon(part.outline);
    d["holes_px"] = polygons(part.holes);
    other_parts.append(d);
  }
  py::dict d;
  d["path"] = p.path;
  d["width"] = p.width_px();
  d["height"] = p.height_px();
  d["shape_source"] = p.shape_source == popup::ShapeSource::Alpha ? "alpha" : "background";
  d["outline_px"] = polygon(p.outline_px);
  d["holes_px"] = polygons(p.holes_px);
  d["other_parts_px"] = other_parts;
  d["dropped_components"] = p.dropped_components;
  d["shape_pixels"] = static_cast<double>(cv::countNonZero(p.mask)) / (p.analysis_scale * p.analysis_scale);
  return d;
}

// Solves with the GIL released; `progress(fraction, best_energy)` is called
// with it held and may return False to cancel.
std::string solve(const std::string& source_path, const std::string& target_path, const std::string& preset,
                  std::uint64_t seed, int max_mechanisms, int max_extended, bool ground_collision, double page_width,
                  double page_height, int threads, double time_limit, int alternatives, bool refine,
                  py::object progress, const std::string& device, double target_shift) {
  popup::DesignOptions request;
  popup::SolveOptions& options = request.solve;
  options.preset = popup::preset_from_string(preset);
  options.seed = seed;
  options.max_mechanisms = max_mechanisms;
  options.max_extended = max_extended;
  options.ground_collision = ground_collision;
  options.threads = threads;
  options.time_limit_s = time_limit;
  options.alternatives = alternatives;
  options.target_shift_mm = target_shift;
  request.page.width_mm = page_width;
  request.page.height_mm = page_height;
  request.refine = refine;
  options.device = popup::device_from_string(device);
  popup::Design design;
  {
    py::gil_scoped_release release;
    design = popup::design_from_pictures(source_path, target_path, request, [&](const popup::Progress& p) {
      if (progress.is_none()) return true;
      py::gil_scoped_acquire acquire;
      const py::object keep_going = progress(p.fraction, p.best_energy);
      return keep_going.is_none() || keep_going.cast<bool>();
    });
  }
  return popup::to_json(design).dump();
}

// Poses of every patch at each t (closed-form kinematics), as an array
// [t][patch][4][4] (mm).
py::array_t<double> poses_at(const popup::Design& design, const std::vector<double>& ts) {
  for (double t : ts)
    if (!(t >= 0.0 && t <= 1.0)) throw popup::Error("poses_at: every t must lie in [0, 1], got " + std::to_string(t));
  const py::ssize_t patches = static_cast<py::ssize_t>(design.mechanism.patches.size());
  py::array_t<double> out({static_cast<py::ssize_t>(ts.size()), patches, py::ssize_t{4}, py::ssize_t{4}});
  auto at = out.mutable_unchecked<4>();
  py::gil_scoped_release release;
  for (size_t s = 0; s < ts.size(); ++s) {
    const std::vector<popup::Pose> poses = popup::patch_poses(design.mechanism, ts[s]);
    for (py::ssize_t p = 0; p < patches; ++p) {
      const Eigen::Matrix4d m = poses[static_cast<size_t>(p)].matrix();
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) at(static_cast<py::ssize_t>(s), p, r, c) = m(r, c);
    }
  }
  return out;
}

int paint(const std::string& design_path, const std::string& out_path, double dpi, const std::string& redundant) {
  popup::PaintOptions options;
  popup::require_in_range("dpi", dpi);
  options.dpi = dpi;
  options.redundant = popup::redundant_paint_from_string(redundant);
  py::gil_scoped_release release;
  return popup::paint_design_file(design_path, out_path, options).faces;
}

// Reads the design from its file so that its texture paths resolve.
py::dict blueprint(const std::string& design_path, const std::string& pdf_path, const std::string& svg_path,
                   const std::string& paper, int dpi, bool duplex) {
  popup::BlueprintOptions options;
  options.paper = popup::paper_from_string(paper);
  options.dpi = dpi;
  options.duplex = duplex;
  popup::Blueprint bp;
  {
    py::gil_scoped_release release;
    bp = popup::make_blueprint(design_path, pdf_path, svg_path, options);
  }
  py::dict d;
  d["pages"] = bp.page_count();
  d["pieces"] = bp.piece_count();
  d["sheets"] = bp.pages.size();
  d["assembly_pages"] = bp.assembly_pages.size();
  d["fill"] = bp.fill();
  d["free_standing"] = bp.free_standing;
  py::list steps, problems;
  for (const popup::AssemblyStep& step : bp.steps) steps.append(step.text);
  for (const popup::CraftProblem& problem : bp.craft_problems) problems.append(problem.message);
  d["steps"] = steps;
  d["craft_problems"] = problems;
  d["paper"] = popup::to_string(bp.paper);
  d["pdf"] = pdf_path;
  d["svg"] = svg_path;
  return d;
}

py::list option_table() {
  py::list out;
  for (const popup::OptionSpec& s : popup::option_table()) {
    py::dict d;
    d["name"] = s.name;
    d["command"] = s.command;
    d["flag"] = s.flag;
    d["type"] = popup::to_string(s.type);
    switch (s.type) {
      case popup::OptionType::Int: d["default"] = static_cast<long long>(s.default_value); break;
      case popup::OptionType::Float: d["default"] = s.default_value; break;
      case popup::OptionType::Bool: d["default"] = s.default_value != 0; break;
      case popup::OptionType::Choice: d["default"] = s.default_choice; break;
    }
    d["min"] = s.type == popup::OptionType::Int ? py::object(py::int_(static_cast<long long>(s.min))) : py::float_(s.min);
    d["max"] = s.type == popup::OptionType::Int ? py::object(py::int_(static_cast<long long>(s.max))) : py::float_(s.max);
    d["choices"] = s.choices;
    d["unit"] = s.unit;
    d["label"] = s.label;
    d["help"] = s.help;
    out.append(d);
  }
  return out;
}

// A solve keyword's default, from the option table.
template <typename T>
T solve_default(const char* name) {
  return static_cast<T>(popup::option_spec(name).default_value);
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
  m.def("solve", &solve, py::arg("source"), py::arg("target"),
        py::arg("preset") = popup::option_spec("preset").default_choice,
        py::arg("seed") = solve_default<std::uint64_t>("seed"),
        py::arg("max_mechanisms") = solve_default<int>("max_mechanisms"),
        py::arg("max_extended") = solve_default<int>("max_extended"),
        py::arg("ground_collision") = solve_default<double>("ground_collision") != 0,
        py::arg("page_width") = solve_default<double>("page_width"),
        py::arg("page_height") = solve_default<double>("page_height"),
        py::arg("threads") = solve_default<int>("threads"), py::arg("time_limit") = solve_default<double>("time_limit"),
        py::arg("alternatives") = solve_default<int>("alternatives"),
        py::arg("refine") = solve_default<double>("refine") != 0, py::arg("progress") = py::none(),
        py::arg("device") = popup::option_spec("device").default_choice,
        py::arg("target_shift") = solve_default<double>("target_shift"),
        "Designs a pop-up from two pictures; returns the design JSON text (best first, alternatives inside).");
  py::class_<popup::Design>(m, "Design",
                            "A design read and checked once (its mechanism rebuilt from the linkage tree), for "
                            "looking at it many times: poses_at costs no parsing.")
      .def(py::init([](const std::string& text) { return parse(text); }), py::arg("design_json"))
      .def("poses_at", &poses_at, py::arg("ts"),
           "Poses of every patch at each state t in [0, 1]: an array [t][patch][4][4] (mm).")
      .def_property_readonly("patch_count", [](const popup::Design& d) { return d.mechanism.patches.size(); })
      .def("to_json", [](const popup::Design& d) { return popup::to_json(d).dump(); }, "The design as JSON text.");
  m.def("poses_at",
        [](const std::string& design_json, const std::vector<double>& ts) { return poses_at(parse(design_json), ts); },
        py::arg("design_json"), py::arg("ts"),
        "Design(design_json).poses_at(ts), reading the design each time: an array [t][patch][4][4] (mm).");
  m.def("paint", &paint, py::arg("design_path"), py::arg("out_path"),
        py::arg("dpi") = popup::option_spec("dpi").default_value,
        py::arg("redundant_paint") = popup::option_spec("redundant_paint").default_choice,
        "Paints both faces of every patch and the page; writes the PNGs beside out_path and the design\n"
        "with its textures there. Returns the number of face textures.");
  m.def("blueprint", &blueprint, py::arg("design_path"), py::arg("pdf_path"), py::arg("svg_path") = "",
        py::arg("paper") = popup::option_spec("paper").default_choice,
        py::arg("dpi") = static_cast<int>(popup::option_spec("blueprint_dpi").default_value),
        py::arg("duplex") = false,
        "Writes the printable blueprint of a design file (PDF, and SVG when svg_path is given); returns "
        "{pages, pieces, sheets, assembly_pages, fill, free_standing, steps, craft_problems, paper, pdf, svg}.");
  m.def("gpu_unavailable_reason", &popup::gpu_unavailable_reason,
        "Empty when solve(device='cuda') can use a GPU; otherwise why not, for the user.");
  m.def("option_table", &option_table,
        "The options the front ends expose: [{name, command, flag, type (int, float, bool, choice), default, min, "
        "max, choices, unit, label, help}], the same the command line parses.");
  m.def("load_pattern", &load_pattern, py::arg("path"), "Loads a picture and returns its shape analysis.");
}
