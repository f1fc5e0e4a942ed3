// popup-book: the command line over the solver.
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "popup/blueprint_writer.h"
#include "popup/collision.h"
#include "popup/degrees_of_freedom.h"
#include "popup/design_file.h"
#include "popup/design_from_pictures.h"
#include "popup/design_painting.h"
#include "popup/error.h"
#include "popup/invariants.h"
#include "popup/pattern.h"
#include "popup/solver.h"

#include <chrono>
#include <cmath>
#include <unistd.h>

namespace {

constexpr const char* kUsage =
    "usage: popup-book <command> [options]\n"
    "\n"
    "commands:\n"
    "  simulate DESIGN.json -o OUT.json [--samples N]   recompute the motion from the linkage tree\n"
    "  check DESIGN.json [--ground-collision on|off]     invariants, degrees of freedom, collisions\n"
    "  solve SOURCE TARGET -o DESIGN.json [options]      design a pop-up from two pictures\n"
    "  paint DESIGN.json -o OUT.json [--dpi N]           paint both faces of every patch\n"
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

constexpr const char* kSolveUsage =
    "usage: popup-book solve SOURCE TARGET -o DESIGN.json [options]\n"
    "\n"
    "Designs a transforming pop-up that shows the SOURCE picture flat and the\n"
    "TARGET picture once the tab is pushed (pictures with transparency, or on a\n"
    "uniform background). Writes the best design with its motion and energy,\n"
    "and the ranked alternatives beside it.\n"
    "\n"
    "options:\n"
    "  --preset fast|paper     fast (default) or the paper's published search\n"
    "  --seed N                random seed (default 1): same seed, same design\n"
    "  --max-mechanisms N      basic mechanisms, 1..5 (default 5)\n"
    "  --max-extended N        extended patches, 0..12 (default 12)\n"
    "  --no-ground-collision   parts may swing below the ground (a free-standing\n"
    "                          piece); by default the page is an obstacle, as it\n"
    "                          is for a pop-up glued into a book\n"
    "  --page-size WxH         page in mm (default 210x210)\n"
    "  --threads N             worker threads (default: every core)\n"
    "  --device auto|cpu|cuda  where the search is evaluated: cuda on the GPU\n"
    "                          (a build with CUDA), cpu on every core; auto, the\n"
    "                          default: the GPU for --preset paper where one can\n"
    "                          be used, the CPU otherwise\n"
    "  --time-limit S          stop after S seconds, keeping the best so far\n"
    "  --alternatives K        designs to keep, 1..20 (default 3)\n"
    "  --no-refine             keep the patches whole (by default the paper\n"
    "                          outside both pictures is cut away)\n"
    "\n"
    "Exits 1 when no collision-free design is found (the best attempt is still\n"
    "written, marked as colliding).\n";

constexpr const char* kPaintUsage =
    "usage: popup-book paint DESIGN.json -o OUT.json [--dpi N]\n"
    "\n"
    "Paints both faces of every patch from the design's two pictures (the face\n"
    "rules of the paper's section 4.4) at N dots per inch (default 300; less\n"
    "for a preview), and the page under the pop-up where a picture shows\n"
    "through; writes one PNG per face (and page.png) into OUT_textures/ beside\n"
    "OUT.json and the design, referencing them, to OUT.json.\n";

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

// The file named by -o (or --output).
std::string output_path(const Arguments& args, const char* missing) {
  for (const char* flag : {"--output", "-o"})
    if (args.flags.count(flag) && !args.flags.at(flag).empty()) return args.flags.at(flag);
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
  const std::string out = output_path(args, "simulate needs -o OUT.json");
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

int check_command(int argc, char** argv) {
  const Arguments args = parse(argc, argv, {"--ground-collision", "--max-step"}, kCheckUsage);
  if (args.positional.size() != 1) throw UsageError{"check takes one design file"};
  const popup::Design design = popup::read_design(args.positional[0]);
  const popup::Mechanism& m = design.mechanism;
  popup::CollisionOptions collision;
  collision.ground_collision = design.ground_collision();
  if (args.flags.count("--ground-collision")) {
    const std::string v = args.flags.at("--ground-collision");
    if (v != "on" && v != "off") throw UsageError{"--ground-collision takes on or off, not '" + v + "'"};
    collision.ground_collision = v == "on";
  }
  if (args.flags.count("--max-step")) collision.max_step_mm = positive_number("--max-step", args.flags.at("--max-step"));

  std::cout << args.positional[0] << ": " << design.tree.nodes.size() << " linkage tree nodes ("
            << design.tree.mechanism_count() << " mechanisms, " << design.tree.extended_patch_count()
            << " extended patches), " << design.tree.parameter_count() << " parameters, " << m.patches.size()
            << " patches, " << m.hinges.size() << " hinges, " << m.slits.size() << " slits\n";
  bool ok = true;
  const popup::DegreesOfFreedom dof = popup::degrees_of_freedom(m);
  std::cout << "degrees of freedom: " << dof.value() << " (" << dof.moving_bodies << " moving bodies, " << dof.joints
            << " joints)  " << verdict(dof.value() == 1) << "\n";
  ok = ok && dof.value() == 1;

  popup::MotionOptions sampling;
  sampling.max_step_mm = 1.0;
  const popup::Motion motion = popup::sample_motion(m, sampling);
  const popup::InvariantReport inv = popup::check_invariants(m, motion);
  std::printf("rigid patches:        error %.2e  %s\n", inv.max_rigidity_error, verdict(inv.max_rigidity_error <= 1e-9));
  std::printf("hinges shared:        gap %.2e mm  %s\n", inv.max_hinge_gap_mm, verdict(inv.max_hinge_gap_mm <= 1e-6));
  std::printf("flat end states:      %.2e mm  %s\n", inv.max_flatness_mm, verdict(inv.max_flatness_mm <= 1e-6));
  std::printf("hinges turn by pi:    error %.2e rad  %s\n", inv.max_hinge_turn_error, verdict(inv.max_hinge_turn_error <= 1e-6));
  std::printf("V-fold angles:        error %.2e  %s\n", inv.max_vm_angle_error, verdict(inv.max_vm_angle_error <= 1e-9));
  std::printf("slide lines:          error %.2e  %s\n", inv.max_slide_line_error, verdict(inv.max_slide_line_error <= 1e-9));
  for (const std::string& f : inv.failures) std::cout << "  " << f << "\n";
  ok = ok && inv.ok();

  const popup::CollisionReport report = popup::find_collisions(m, collision);
  std::cout << "collisions (" << report.samples << " states, page "
            << (collision.ground_collision ? "is an obstacle" : "not an obstacle") << "): "
            << (report.collision_free ? "none" : std::to_string(report.collisions.size()) + " pairs") << "  "
            << verdict(report.collision_free) << "\n"
            << report.describe(m);
  ok = ok && report.collision_free;
  std::cout << (ok ? "all checks passed\n" : "some checks FAILED\n");
  return ok ? 0 : 1;
}

// WxH in millimetres.
void page_size(const std::string& text, double& width, double& height) {
  const size_t x = text.find_first_of("xX");
  if (x == std::string::npos) throw UsageError{"--page-size takes WxH in mm (e.g. 210x297), not '" + text + "'"};
  width = positive_number("--page-size", text.substr(0, x));
  height = positive_number("--page-size", text.substr(x + 1));
}

int solve_command(int argc, char** argv) {
  const Arguments args = parse(argc, argv,
                               {"-o", "--output", "--preset", "--seed", "--max-mechanisms", "--max-extended",
                                "--page-size", "--threads", "--device", "--time-limit", "--alternatives"},
                               kSolveUsage, {"--ground-collision", "--no-ground-collision", "--no-refine"});
  if (args.positional.size() != 2) throw UsageError{"solve takes two pictures: SOURCE and TARGET"};
  const std::string out = output_path(args, "solve needs -o DESIGN.json");
  auto flag = [&](const char* name) { return args.flags.count(name) ? args.flags.at(name) : std::string(); };

  popup::DesignOptions request;
  popup::SolveOptions& options = request.solve;
  if (!flag("--preset").empty()) {
    if (flag("--preset") != "fast" && flag("--preset") != "paper")
      throw UsageError{"--preset takes fast or paper, not '" + flag("--preset") + "'"};
    options.preset = popup::preset_from_string(flag("--preset"));
  }
  if (!flag("--seed").empty()) options.seed = static_cast<std::uint64_t>(whole_number("--seed", flag("--seed"), 0, 2147483647));
  if (!flag("--max-mechanisms").empty()) options.max_mechanisms = whole_number("--max-mechanisms", flag("--max-mechanisms"), 1, 5);
  if (!flag("--max-extended").empty()) options.max_extended = whole_number("--max-extended", flag("--max-extended"), 0, 12);
  if (!flag("--threads").empty()) options.threads = whole_number("--threads", flag("--threads"), 1, 256);
  if (!flag("--device").empty()) {
    if (flag("--device") != "auto" && flag("--device") != "cpu" && flag("--device") != "cuda")
      throw UsageError{"--device takes auto, cpu or cuda, not '" + flag("--device") + "'"};
    options.device = popup::device_from_string(flag("--device"));
  }
  if (!flag("--alternatives").empty()) options.alternatives = whole_number("--alternatives", flag("--alternatives"), 1, 20);
  if (!flag("--time-limit").empty()) options.time_limit_s = positive_number("--time-limit", flag("--time-limit"));
  if (args.flags.count("--ground-collision") && args.flags.count("--no-ground-collision"))
    throw UsageError{"--ground-collision and --no-ground-collision contradict each other"};
  options.ground_collision = args.flags.count("--no-ground-collision") == 0;
  request.refine = args.flags.count("--no-refine") == 0;
  if (!flag("--page-size").empty()) page_size(flag("--page-size"), request.page.width_mm, request.page.height_mm);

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
              design.solve["configuration"].get<std::string>().c_str(), design.solve["evaluations"].get<long long>(),
              design.solve["seconds"].get<double>(), design.solve["timed_out"].get<bool>() ? " (time limit reached)" : "");
  if (!design.refinement.empty()) {
    const nlohmann::json& r = design.refinement;
    if (r.contains("undone"))
      std::printf("refinement undone: %s\n", r["undone"].get<std::string>().c_str());
    else
      std::printf("refined %zu patches: %.0f mm^2 of paper cut; redundant %.0f + %.0f mm^2 -> %.0f + %.0f mm^2\n",
                  r["cropped_patches"].size(), r["removed_mm2"].get<double>(), r["before"]["redundant_mm2"][0].get<double>(),
                  r["before"]["redundant_mm2"][1].get<double>(), r["after"]["redundant_mm2"][0].get<double>(),
                  r["after"]["redundant_mm2"][1].get<double>());
  }
  if (!e.collision_free) {
    std::fprintf(stderr, "popup-book: no collision-free design found; the best attempt, written, collides\n");
    return 1;
  }
  return 0;
}

int paint_command(int argc, char** argv) {
  const Arguments args = parse(argc, argv, {"-o", "--output", "--dpi"}, kPaintUsage);
  if (args.positional.size() != 1) throw UsageError{"paint takes one design file"};
  const std::string out = output_path(args, "paint needs -o OUT.json");
  popup::PaintOptions options;
  if (args.flags.count("--dpi")) options.dpi = whole_number("--dpi", args.flags.at("--dpi"), 10, 1200);

  const popup::PaintedDesign painted = popup::paint_design_file(args.positional[0], out, options);
  std::cout << "wrote " << out << " and " << painted.faces << " face textures and the page's at " << options.dpi
            << " dpi in " << painted.folder << "\n";
  return 0;
}

int blueprint_command(int argc, char** argv) {
  const Arguments args = parse(argc, argv, {"-o", "--output", "--svg", "--paper", "--dpi"}, kBlueprintUsage, {"--duplex"});
  if (args.positional.size() != 1) throw UsageError{"blueprint takes one design file"};
  const std::string out = output_path(args, "blueprint needs -o OUT.pdf");
  popup::BlueprintOptions options;
  if (args.flags.count("--paper")) {
    const std::string paper = args.flags.at("--paper");
    if (paper != "a4" && paper != "letter") throw UsageError{"--paper takes a4 or letter, not '" + paper + "'"};
    options.paper = popup::paper_from_string(paper);
  }
  if (args.flags.count("--dpi")) options.dpi = whole_number("--dpi", args.flags.at("--dpi"), 30, 1200);
  options.duplex = args.flags.count("--duplex") > 0;
  const std::string svg = args.flags.count("--svg") ? args.flags.at("--svg") : "";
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

}  // namespace

int main(int argc, char** argv) {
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
  } catch (const std::exception& e) {
    std::cerr << "popup-book: internal error: " << e.what() << "\n";
    return 3;
  }
}
