// popup-book: the command line over the solver.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <iomanip>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "popup/blueprint_writer.h"
#include "popup/design_check.h"
#include "popup/design_file.h"
#include "popup/design_from_pictures.h"
#include "popup/design_painting.h"
#include "popup/error.h"
#include "popup/invariants.h"
#include "popup/option_table.h"
#include "popup/output_file.h"
#include "popup/pattern.h"
#include "popup/solver.h"

#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <new>
#include <unistd.h>

namespace {

constexpr const char* kUsage =
    "usage: popup-book <command> [options]\n"
    "\n"
    "commands:\n"
    "  simulate DESIGN.json -o OUT.json [--samples N]   recompute the motion from the linkage tree\n"
    "  check DESIGN.json [--ground-collision on|off]     invariants, degrees of freedom, collisions\n"
    "  solve SOURCE TARGET -o DESIGN.json [options]      design a pop-up from two pictures\n"
    "  paint DESIGN.json -o OUT.json [--dpi N] [--redundant-paint page|average]\n"
    "                                                    paint both faces of every patch\n"
    "  blueprint DESIGN.json -o OUT.pdf [--svg OUT.svg]  the printable pieces, to cut, fold and glue\n"
    "\n"
    "Run 'popup-book <command> --help' for a command's options.\n";

constexpr const char* kSimulateUsage =
    "usage: popup-book simulate DESIGN.json -o OUT.json [--samples N] [--max-step MM]\n"
    "\n"
    "Rebuilds the patches, hinges and slits from the design's linkage tree\n"
    "(whatever geometry the file holds) and writes the design with its motion:\n"
    "at least N states (default 64, at least 64), more where some vertex would\n"
    "move over MM millimetres (default 1) between neighbouring states.\n";

constexpr const char* kCheckUsage =
    "usage: popup-book check DESIGN.json [--ground-collision on|off] [--max-step MM]\n"
    "\n"
    "Prints the kinematic invariants, the degrees of freedom and any collision\n"
    "(which patches, for which t). The page counts as an obstacle when the\n"
    "design's options say so, or as --ground-collision says. States are taken\n"
    "so that no vertex moves over MM millimetres (default 0.1) between them.\n"
    "Exits 1 when anything fails.\n";

// The options part is written from the option table (option_table.h).
constexpr const char* kSolveUsageHead =
    "usage: popup-book solve SOURCE TARGET -o DESIGN.json [options]\n"
    "\n"
    "Designs a transforming pop-up that shows the SOURCE picture flat and the\n"
    "TARGET picture once the tab is pushed (pictures with transparency, or on a\n"
    "uniform background). Writes the best design with its motion and energy,\n"
    "and the ranked alternatives beside it.\n"
    "\n"
    "options:\n";

constexpr const char* kSolveUsageTail =
    "\n"
    "Exits 1 when no collision-free design is found (the best attempt is still\n"
    "written, marked as colliding).\n";

constexpr const char* kPaintUsage =
    "usage: popup-book paint DESIGN.json -o OUT.json [--dpi N] [--redundant-paint page|average]\n"
    "\n"
    "Paints both faces of every patch from the design's two pictures (the face\n"
    "rules of the paper's section 4.4) at N dots per inch (default 300; less\n"
    "for a preview), and the page under the pop-up where a picture shows\n"
    "through; writes one PNG per face (and page.png) into OUT_textures/ beside\n"
    "OUT.json and the design, referencing them, to OUT.json. Paper that no\n"
    "picture covers is painted the page's own colour, or with --redundant-paint\n"
    "average the average colour of the two pictures, as the paper does.\n";

constexpr const char* kBlueprintUsage =
    "usage: popup-book blueprint DESIGN.json -o OUT.pdf [--svg OUT.svg] [--paper a4|letter] [--dpi N] [--duplex]\n"
    "\n"
    "Writes the printable blueprint: every patch at true scale, its front and\n"
    "reverse side by side to fold and glue back to back, glue tabs on the hinges\n"
    "labelled with where they go, slits, the pull-tab and part numbers, packed\n"
    "on A4 (default) or Letter sheets with a scale bar on each; then the\n"
    "assembly pages. --svg also writes the sheets as SVG with separate cut, fold\n"
    "and print layers for cutting machines. Painted textures (popup-book paint)\n"
    "are printed on the faces at up to N dots per inch (default 300).\n"
    "--duplex prints every piece once, one layer thick: its front on the front\n"
    "of the sheet and its reverse registered on the back (print double-sided,\n"
    "flipping on the long edge), so nothing is folded and glued back to back.\n"
    "A design whose parts swing below its ground gets a free-standing build.\n";

struct UsageError {
  std::string message;
};

// Parses "COMMAND FILE [--flag value]..." with a fixed set of flags.
struct Arguments {
  std::vector<std::string> positional;
  std::map<std::string, std::string> flags;
};

Arguments parse(int argc, char** argv, const std::vector<std::string>& known, const char* usage,
                const std::vector<std::string>& switches = {}) {
  Arguments args;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      std::cout << usage;
      std::exit(0);
    }
    if (!a.empty() && a[0] == '-') {
      bool is_switch = false;
      for (const std::string& k : switches) is_switch = is_switch || k == a;
      if (is_switch) {
        args.flags[a] = "on";
        continue;
      }
      bool ok = false;
      for (const std::string& k : known) ok = ok || k == a;
      if (!ok) throw UsageError{"unknown option '" + a + "'"};
      if (i + 1 >= argc) throw UsageError{"option '" + a + "' needs a value"};
      args.flags[a] = argv[++i];
    } else {
      args.positional.push_back(a);
    }
  }
  return args;
}

// The file named by -o (or --output), checked writable before any work.
std::string output_path(const Arguments& args, const char* missing, const char* what) {
  for (const char* flag : {"--output", "-o"}) {
    if (!args.flags.count(flag)) continue;
    if (args.flags.at(flag).empty()) throw UsageError{std::string(flag) + " needs a file name, not an empty one"};
    popup::check_output_path(args.flags.at(flag), what);
    return args.flags.at(flag);
  }
  throw UsageError{missing};
}

double positive_number(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || !(v > 0) || v > 1e6)
    throw UsageError{flag + " takes a positive number, not '" + text + "'"};
  return v;
}

int whole_number(const std::string& flag, const std::string& text, int lo, int hi) {
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (end == text.c_str() || *end != '\0' || v < lo || v > hi)
    throw UsageError{flag + " takes a whole number from " + std::to_string(lo) + " to " + std::to_string(hi) +
                     ", not '" + text + "'"};
  return static_cast<int>(v);
}

int simulate_command(int argc, char** argv) {
  const Arguments args = parse(argc, argv, {"-o", "--output", "--samples", "--max-step"}, kSimulateUsage);
  if (args.positional.size() != 1) throw UsageError{"simulate takes one design file"};
  const std::string out = output_path(args, "simulate needs -o OUT.json", "design file");
  popup::MotionOptions options;
  if (args.flags.count("--samples")) options.min_samples = whole_number("--samples", args.flags.at("--samples"), 64, 100000);
  if (args.flags.count("--max-step")) options.max_step_mm = positive_number("--max-step", args.flags.at("--max-step"));
  popup::Design design = popup::read_design(args.positional[0], popup::Derived::Recompute);
  popup::simulate(design, options);
  popup::write_design(design, out);
  std::cout << "wrote " << out << ": " << design.mechanism.patches.size() << " patches, "
            << design.mechanism.hinges.size() << " hinges, " << design.motion.t.size() << " states\n";
  return 0;
}

const char* verdict(bool ok) { return ok ? "ok" : "FAIL"; }

// Where solve moved a picture from the page's centre (where it puts each
// picture), as a line; where it stayed, a line only if `say_centred`.
std::string placement_note(const Eigen::Vector4d& bounds, const std::string& subject, bool say_centred) {
  const popup::Vec2 shift(0.5 * (bounds[0] + bounds[2]), 0.5 * (bounds[1] + bounds[3]));
  std::ostringstream line;
  const char* sep = "";
  for (const auto& [along, positive, negative] :
       {std::tuple{shift.x(), "right", "left"}, std::tuple{shift.y(), "up", "down"}})
    if (std::abs(along) >= 0.05) {
      line << sep << std::round(std::abs(along) * 10) / 10 << " mm " << (along > 0 ? positive : negative);
      sep = ", ";
    }
  if (line.str().empty()) return say_centred ? subject + " stays at the page's centre\n" : "";
  return subject + " moved " + line.str() + " from the page's centre, where the pop-up shows it better\n";
}

// What a reader sees of each flat state, as solve and check print it.
void print_fidelity(const popup::Fidelity& f) {
  for (int s = 0; s < 2; ++s)
    std::printf("%s state: IoU %.3f with the %s picture; %.0f%% of the paper seen is outside it, %.0f%% of it is bare\n",
                s == 0 ? "first" : "second", f.iou[s], s == 0 ? "source" : "target", 100.0 * f.redundant_share[s],
                100.0 * f.unrepresented_share[s]);
}

int check_command(int argc, char** argv) {
  const Arguments args = parse(argc, argv, {"--ground-collision", "--max-step"}, kCheckUsage);
  if (args.positional.size() != 1) throw UsageError{"check takes one design file"};
  const popup::Design design = popup::read_design(args.positional[0]);
  const popup::Mechanism& m = design.mechanism;
  popup::DesignCheckOptions options;
  if (args.flags.count("--ground-collision")) {
    const std::string v = args.flags.at("--ground-collision");
    if (v != "on" && v != "off") throw UsageError{"--ground-collision takes on or off, not '" + v + "'"};
    options.ground_collision = v == "on";
  }
  if (args.flags.count("--max-step"))
    options.collision.max_step_mm = positive_number("--max-step", args.flags.at("--max-step"));

  std::cout << args.positional[0] << ": " << design.tree.nodes.size() << " linkage tree nodes ("
            << design.tree.mechanism_count() << " mechanisms, " << design.tree.extended_patch_count()
            << " extended patches), " << design.tree.parameter_count() << " parameters, " << m.patches.size()
            << " patches, " << m.hinges.size() << " hinges, " << m.slits.size() << " slits\n";
  const popup::DesignCheck check = popup::check_design(design, options);
  const popup::DegreesOfFreedom& dof = check.degrees_of_freedom;
  std::cout << "degrees of freedom: " << dof.value() << " (" << dof.moving_bodies << " moving bodies, " << dof.joints
            << " joints)  " << verdict(dof.value() == 1) << "\n";

  const popup::InvariantReport& inv = check.invariants;
  const popup::InvariantTolerances& tol = options.tolerances;
  std::printf("rigid patches:        error %.2e  %s\n", inv.max_rigidity_error, verdict(inv.max_rigidity_error <= tol.rigidity));
  std::printf("hinges shared:        gap %.2e mm  %s\n", inv.max_hinge_gap_mm, verdict(inv.max_hinge_gap_mm <= tol.hinge_gap_mm));
  std::printf("flat end states:      %.2e mm  %s\n", inv.max_flatness_mm, verdict(inv.max_flatness_mm <= tol.flatness_mm));
  std::printf("hinges turn by pi:    error %.2e rad  %s\n", inv.max_hinge_turn_error, verdict(inv.max_hinge_turn_error <= tol.hinge_turn));
  std::printf("V-fold angles:        error %.2e  %s\n", inv.max_vm_angle_error, verdict(inv.max_vm_angle_error <= tol.angle));
  std::printf("slide lines:          error %.2e  %s\n", inv.max_slide_line_error, verdict(inv.max_slide_line_error <= tol.slide_line));
  for (const std::string& f : inv.failures) std::cout << "  " << f << "\n";

  const popup::CollisionReport& report = check.collisions;
  std::cout << "collisions (" << report.samples << " states, page "
            << (check.ground_collision ? "is an obstacle" : "not an obstacle") << "): "
            << (report.collision_free ? "none" : std::to_string(report.collisions.size()) + " pairs") << "  "
            << verdict(report.collision_free) << "\n"
            << report.describe(m);
  // Fidelity is what a reader sees, not a check of the mechanism: it is
  // printed, never failed.
  try {
    const auto [source, target] = popup::design_pictures(
        design, std::filesystem::absolute(args.positional[0]).parent_path().string());
    std::cout << std::flush;
    print_fidelity(popup::fidelity(m, source, target));
  } catch (const popup::Error& e) {
    std::cout << "fidelity: unknown (" << e.what() << ")\n";
  }
  std::cout << (check.ok() ? "all checks passed\n" : "some checks FAILED\n");
  return check.ok() ? 0 : 1;
}

std::string shown(double v) {
  std::ostringstream out;
  out << std::setprecision(12) << v;
  return out.str();
}

std::string range_text(const popup::OptionSpec& s) {
  return shown(s.min) + " to " + shown(s.max) + (s.unit.empty() ? "" : " " + s.unit);
}

// "auto, cpu or cuda"
std::string choices_text(const popup::OptionSpec& s) {
  std::string text;
  for (size_t i = 0; i < s.choices.size(); ++i)
    text += (i == 0 ? "" : i + 1 == s.choices.size() ? " or " : ", ") + s.choices[i];
  return text;
}

// A value for a table option's flag, checked against the table's range.
double table_number(const popup::OptionSpec& s, const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double v = s.type == popup::OptionType::Int ? static_cast<double>(std::strtoll(text.c_str(), &end, 10))
                                                    : std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || !(v >= s.min && v <= s.max))
    throw UsageError{flag + " takes " + (s.type == popup::OptionType::Int ? "a whole number" : "a number") + " from " +
                     range_text(s) + ", not '" + text + "'"};
  return v;
}

std::string table_choice(const popup::OptionSpec& s, const std::string& text) {
  for (const std::string& c : s.choices)
    if (c == text) return c;
  throw UsageError{s.flag + " takes " + choices_text(s) + ", not '" + text + "'"};
}

std::string negated(const std::string& flag) { return "--no-" + flag.substr(2); }

std::string solve_usage() {
  std::string text = kSolveUsageHead;
  for (const popup::OptionSpec& s : popup::option_table()) {
    if (s.command != "solve" || s.name == "page_height") continue;
    std::string line, detail;
    if (s.name == "page_width") {
      text += "  " + s.flag + " WxH\n      The page the pop-up is glued on: each side " + range_text(s) +
              ", default " + shown(s.default_value) + "x" + shown(popup::option_spec("page_height").default_value) +
              "\n";
      continue;
    }
    if (s.type == popup::OptionType::Bool) {
      line = s.default_value != 0 ? negated(s.flag) : s.flag;
      detail = std::string("turns it ") + (s.default_value != 0 ? "off (on by default)" : "on (off by default)");
    } else if (s.type == popup::OptionType::Choice) {
      line = s.flag + " ";
      for (size_t i = 0; i < s.choices.size(); ++i) line += (i ? "|" : "") + s.choices[i];
      detail = "default " + s.default_choice;
    } else {
      line = s.flag + (s.type == popup::OptionType::Int ? " N" : " X");
      detail = range_text(s) + ", default " + shown(s.default_value);
    }
    text += "  " + line + "\n      " + s.help + "; " + detail + "\n";
  }
  return text + kSolveUsageTail;
}

int solve_command(int argc, char** argv) {
  std::vector<std::string> known = {"-o", "--output"}, switches;
  for (const popup::OptionSpec& s : popup::option_table()) {
    if (s.command != "solve" || s.name == "page_height") continue;
    if (s.type == popup::OptionType::Bool) {
      switches.push_back(s.flag);
      switches.push_back(negated(s.flag));
    } else {
      known.push_back(s.flag);
    }
  }
  const std::string usage = solve_usage();
  const Arguments args = parse(argc, argv, known, usage.c_str(), switches);
  if (args.positional.size() != 2) throw UsageError{"solve takes two pictures: SOURCE and TARGET"};
  const std::string out = output_path(args, "solve needs -o DESIGN.json", "design file");
  auto given = [&](const std::string& flag) { return args.flags.count(flag) != 0; };
  // Each option's value: the flag's, else the table's default.
  auto number = [&](const char* name) {
    const popup::OptionSpec& s = popup::option_spec(name);
    return given(s.flag) ? table_number(s, s.flag, args.flags.at(s.flag)) : s.default_value;
  };
  auto choice = [&](const char* name) {
    const popup::OptionSpec& s = popup::option_spec(name);
    return given(s.flag) ? table_choice(s, args.flags.at(s.flag)) : s.default_choice;
  };
  auto toggle = [&](const char* name) {
    const popup::OptionSpec& s = popup::option_spec(name);
    if (given(s.flag) && given(negated(s.flag)))
      throw UsageError{s.flag + " and " + negated(s.flag) + " contradict each other"};
    return given(s.flag) || (s.default_value != 0 && !given(negated(s.flag)));
  };

  popup::DesignOptions request;
  popup::SolveOptions& options = request.solve;
  options.preset = popup::preset_from_string(choice("preset"));
  options.seed = static_cast<std::uint64_t>(number("seed"));
  options.max_mechanisms = static_cast<int>(number("max_mechanisms"));
  options.max_extended = static_cast<int>(number("max_extended"));
  options.threads = static_cast<int>(number("threads"));
  options.device = popup::device_from_string(choice("device"));
  options.alternatives = static_cast<int>(number("alternatives"));
  options.time_limit_s = number("time_limit");
  options.target_shift_mm = number("target_shift");
  options.ground_collision = toggle("ground_collision");
  request.refine = toggle("refine");
  request.page.width_mm = popup::option_spec("page_width").default_value;
  request.page.height_mm = popup::option_spec("page_height").default_value;
  if (given("--page-size")) {
    const std::string text = args.flags.at("--page-size");
    const size_t x = text.find_first_of("xX");
    if (x == std::string::npos) throw UsageError{"--page-size takes WxH in mm (e.g. 210x297), not '" + text + "'"};
    request.page.width_mm = table_number(popup::option_spec("page_width"), "--page-size", text.substr(0, x));
    request.page.height_mm = table_number(popup::option_spec("page_height"), "--page-size", text.substr(x + 1));
  }

  // Progress: a line redrawn on a terminal, a line every few seconds otherwise.
  const bool terminal = isatty(STDERR_FILENO);
  auto last_line = std::chrono::steady_clock::now();
  const popup::Design design =
      popup::design_from_pictures(args.positional[0], args.positional[1], request, [&](const popup::Progress& p) {
        const auto now = std::chrono::steady_clock::now();
        if (now - last_line > (terminal ? std::chrono::milliseconds(200) : std::chrono::milliseconds(5000))) {
          last_line = now;
          std::fprintf(stderr, "%s%5.1f%%  best E %.4f  %lld evaluations  %.1f s%s", terminal ? "\r" : "",
                       100.0 * p.fraction, p.best_energy, p.evaluations, p.seconds, terminal ? "   " : "\n");
        }
        return true;
      });
  if (terminal) std::fprintf(stderr, "\n");
  popup::write_design(design, out);
  const popup::EnergyTerms& e = *design.energy;
  std::printf("wrote %s: E %.4f (Ec %.4f, Ea %.4f, Ef %.4f), %s, %s; %lld evaluations in %.1f s%s\n", out.c_str(), e.E,
              e.Ec, e.Ea, e.Ef, e.collision_free ? "collision-free" : "COLLIDING",
              design.solve->configuration.c_str(), design.solve->evaluations, design.solve->seconds,
              design.solve->timed_out ? " (time limit reached)" : "");
  if (design.refinement) {
    const popup::RefinementReport& r = *design.refinement;
    if (!r.grown_patches.empty())
      std::printf("grew %zu patches by %.0f mm^2 of paper that lies inside both pictures\n", r.grown_patches.size(),
                  r.added_mm2);
    std::printf("refined %zu patches: %.0f mm^2 of paper cut; redundant %.0f + %.0f mm^2 -> %.0f + %.0f mm^2\n",
                r.cropped_patches.size(), r.removed_mm2, r.before.redundant[0], r.before.redundant[1],
                r.after.redundant[0], r.after.redundant[1]);
    for (const popup::KeptWhole& k : r.kept_whole) std::printf("  patch %d kept whole: %s\n", k.patch, k.why.c_str());
  }
  if (design.fidelity) print_fidelity(*design.fidelity);
  std::cout << placement_note(design.target->bounds, "the target picture", false);
  // Each a design of its own (another growth), kept in the file; the add-on's
  // Ranked Designs panel builds any of them.
  for (size_t k = 0; k < design.alternatives.size(); ++k) {
    const popup::Alternative& a = design.alternatives[k];
    std::printf("ranked design %zu: ", k + 2);
    if (a.fidelity) std::printf("IoU %.3f / %.3f, ", a.fidelity->iou[0], a.fidelity->iou[1]);
    std::printf("%s, %s\n", a.energy.collision_free ? "collision-free" : "COLLIDING", a.configuration.c_str());
    if (a.target_bounds) std::cout << placement_note(*a.target_bounds, "  its target picture", true);
  }
  if (!e.collision_free) {
    std::fprintf(stderr, "popup-book: no collision-free design found; the best attempt, written, collides\n");
    return 1;
  }
  return 0;
}

int paint_command(int argc, char** argv) {
  const Arguments args = parse(argc, argv, {"-o", "--output", "--dpi", "--redundant-paint"}, kPaintUsage);
  if (args.positional.size() != 1) throw UsageError{"paint takes one design file"};
  const std::string out = output_path(args, "paint needs -o OUT.json", "design file");
  popup::PaintOptions options;
  if (args.flags.count("--dpi")) options.dpi = table_number(popup::option_spec("dpi"), "--dpi", args.flags.at("--dpi"));
  if (args.flags.count("--redundant-paint"))
    options.redundant = popup::redundant_paint_from_string(
        table_choice(popup::option_spec("redundant_paint"), args.flags.at("--redundant-paint")));

  const popup::PaintedDesign painted = popup::paint_design_file(args.positional[0], out, options);
  std::cout << "wrote " << out << " and " << painted.faces << " face textures and the page's at " << options.dpi
            << " dpi in " << painted.folder << "\n";
  return 0;
}

int blueprint_command(int argc, char** argv) {
  const Arguments args = parse(argc, argv, {"-o", "--output", "--svg", "--paper", "--dpi"}, kBlueprintUsage, {"--duplex"});
  if (args.positional.size() != 1) throw UsageError{"blueprint takes one design file"};
  const std::string out = output_path(args, "blueprint needs -o OUT.pdf", "PDF");
  popup::BlueprintOptions options;
  if (args.flags.count("--paper")) {
    options.paper = popup::paper_from_string(table_choice(popup::option_spec("paper"), args.flags.at("--paper")));
  }
  if (args.flags.count("--dpi"))
    options.dpi = static_cast<int>(table_number(popup::option_spec("blueprint_dpi"), "--dpi", args.flags.at("--dpi")));
  options.duplex = args.flags.count("--duplex") > 0;
  const std::string svg = args.flags.count("--svg") ? args.flags.at("--svg") : "";
  if (args.flags.count("--svg")) {
    if (svg.empty()) throw UsageError{"--svg needs a file name, not an empty one"};
    popup::check_output_path(svg, "SVG");
  }
  const popup::Blueprint bp = popup::make_blueprint(args.positional[0], out, svg, options);
  std::cout << "wrote " << out << (svg.empty() ? "" : " and " + svg) << ": " << bp.piece_count() << " pieces on "
            << bp.pages.size() << " " << popup::to_string(options.paper) << " sheets and " << bp.assembly_pages.size()
            << " assembly page" << (bp.assembly_pages.size() == 1 ? "" : "s") << " (" << bp.page_count() << " pages), "
            << std::lround(100.0 * bp.fill()) << "% of the sheets' printable area is paper\n";
  if (bp.free_standing)
    std::cout << "the pop-up stands free: parts swing below its ground, so the steps glue it onto no page "
                 "(solve with ground collision, the default, for one to glue into a book)\n";
  for (const popup::CraftProblem& problem : bp.craft_problems) std::cerr << "warning: " << problem.message << "\n";
  return 0;
}

// Ctrl-C or a kill: the temporary files of unfinished outputs go, the
// previous outputs stay, and the process ends by the signal as it would have.
void on_interrupt(int signal_number) {
  popup::remove_partial_outputs();
  std::signal(signal_number, SIG_DFL);
  std::raise(signal_number);
}

}  // namespace

// The whole command line but for the signal handlers: main, and the test
// runner that forks it for each of many command lines (tests/tools).
int popup_book_main(int argc, char** argv) {
  try {
    if (argc < 2) throw UsageError{"no command given"};
    const std::string command = argv[1];
    if (command == "-h" || command == "--help" || command == "help") {
      std::cout << kUsage;
      return 0;
    }
    if (command == "simulate") return simulate_command(argc, argv);
    if (command == "check") return check_command(argc, argv);
    if (command == "solve") return solve_command(argc, argv);
    if (command == "paint") return paint_command(argc, argv);
    if (command == "blueprint") return blueprint_command(argc, argv);
    throw UsageError{"unknown command '" + command + "'"};
  } catch (const UsageError& e) {
    std::cerr << "popup-book: " << e.message << "\n\n" << kUsage;
    return 2;
  } catch (const popup::Error& e) {
    std::cerr << "popup-book: " << e.what() << "\n";
    return 1;
  } catch (const std::bad_alloc&) {
    std::cerr << "popup-book: out of memory: the pictures or the design are too large for this machine\n";
    return 1;
  } catch (const std::filesystem::filesystem_error& e) {
    std::cerr << "popup-book: " << e.path1().string() << ": " << e.code().message() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "popup-book: internal error: " << e.what() << "\n";
    return 3;
  }
}

#ifndef POPUP_CLI_WITHOUT_MAIN
int main(int argc, char** argv) {
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
  return popup_book_main(argc, argv);
}
#endif
