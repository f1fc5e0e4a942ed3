// popup-book: the command line over the solver.
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "popup/collision.h"
#include "popup/degrees_of_freedom.h"
#include "popup/design_file.h"
#include "popup/error.h"
#include "popup/invariants.h"
#include "popup/painting.h"
#include "popup/pattern.h"
#include "popup/solver.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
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
    "  --ground-collision      the page is an obstacle (pop-ups inside a book)\n"
    "  --page-size WxH         page in mm (default 210x210)\n"
    "  --threads N             worker threads (default: every core)\n"
    "  --device auto|cpu|cuda  where the search is evaluated: cuda on the GPU\n"
    "                          (a build with CUDA), cpu on every core; auto, the\n"
    "                          default, is the CPU while the GPU is not faster\n"
    "  --time-limit S          stop after S seconds, keeping the best so far\n"
    "  --alternatives K        designs to keep, 1..20 (default 3)\n"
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
                               kSolveUsage, {"--ground-collision"});
  if (args.positional.size() != 2) throw UsageError{"solve takes two pictures: SOURCE and TARGET"};
  const std::string out = output_path(args, "solve needs -o DESIGN.json");
  auto flag = [&](const char* name) { return args.flags.count(name) ? args.flags.at(name) : std::string(); };

  popup::SolveOptions options;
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
  options.ground_collision = args.flags.count("--ground-collision") > 0;
  popup::PageOptions page;
  if (!flag("--page-size").empty()) page_size(flag("--page-size"), page.width_mm, page.height_mm);

  popup::Pattern source = popup::load_pattern(args.positional[0]);
  popup::Pattern target = popup::load_pattern(args.positional[1]);
  popup::place_on_page(source, target, page);

  // Progress: a line redrawn on a terminal, a line every few seconds otherwise.
  const bool terminal = isatty(STDERR_FILENO);
  auto last_line = std::chrono::steady_clock::now();
  const popup::SolveResult result = popup::solve(source, target, options, [&](const popup::Progress& p) {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_line > (terminal ? std::chrono::milliseconds(200) : std::chrono::milliseconds(5000))) {
      last_line = now;
      std::fprintf(stderr, "%s%5.1f%%  best E %.4f  %lld evaluations  %.1f s%s", terminal ? "\r" : "",
                   100.0 * p.fraction, p.best_energy, p.evaluations, p.seconds, terminal ? "   " : "\n");
    }
    return true;
  });
  if (terminal) std::fprintf(stderr, "\n");
  if (result.solutions.empty())
    throw popup::Error("no valid design found for these pictures; try more mechanisms or extended patches");

  const popup::Solution& best = result.solutions.front();
  popup::Design design;
  design.page_width_mm = page.width_mm;
  design.page_height_mm = page.height_mm;
  design.source = popup::PatternReference{args.positional[0], source.bounds_mm()};
  design.target = popup::PatternReference{args.positional[1], target.bounds_mm()};
  design.options = {{"preset", popup::to_string(options.preset)},
                    {"seed", options.seed},
                    {"max_mechanisms", options.max_mechanisms},
                    {"max_extended", options.max_extended},
                    {"ground_collision", options.ground_collision},
                    {"time_limit", options.time_limit_s},
                    {"alternatives", options.alternatives}};
  design.tree = best.tree;
  popup::simulate(design);
  design.energy = best.energy;
  for (size_t i = 1; i < result.solutions.size(); ++i)
    design.alternatives.push_back({{"energy", popup::energy_to_json(result.solutions[i].energy)},
                                   {"configuration", result.solutions[i].configuration.describe()},
                                   {"linkage_tree", popup::tree_to_json(result.solutions[i].tree)}});
  const popup::SolveStats& stats = result.stats;
  design.solve = {{"preset", popup::to_string(options.preset)},
                  {"configuration", best.configuration.describe()},
                  {"evaluations", stats.evaluations},
                  {"seconds", stats.seconds},
                  {"evaluations_per_second", stats.seconds > 0 ? static_cast<double>(stats.evaluations) / stats.seconds : 0.0},
                  {"configurations", stats.configurations},
                  {"device", popup::to_string(stats.device)},
                  {"cancelled", stats.cancelled},
                  {"timed_out", stats.timed_out}};
  popup::write_design(design, out);
  const popup::EnergyTerms& e = best.energy;
  std::printf("wrote %s: E %.4f (Ec %.4f, Ea %.4f, Ef %.4f), %s, %s; %lld evaluations in %.1f s%s\n", out.c_str(), e.E,
              e.Ec, e.Ea, e.Ef, e.collision_free ? "collision-free" : "COLLIDING", best.configuration.describe().c_str(),
              stats.evaluations, stats.seconds, stats.timed_out ? " (time limit reached)" : "");
  if (!e.collision_free) {
    std::fprintf(stderr, "popup-book: no collision-free design found; the best attempt, written, collides\n");
    return 1;
  }
  return 0;
}

// A picture placed where the design says it lies on the page.
popup::Pattern placed_picture(const popup::PatternReference& ref, const std::filesystem::path& design_dir) {
  std::filesystem::path path = ref.path;
  if (path.is_relative() && !std::filesystem::exists(path)) path = design_dir / path;
  popup::Pattern p = popup::load_pattern(path.string());
  p.placement.mm_per_px = (ref.bounds[2] - ref.bounds[0]) / p.width_px();
  p.placement.origin_mm = popup::Vec2(ref.bounds[0], ref.bounds[3]);
  return p;
}

int paint_command(int argc, char** argv) {
  const Arguments args = parse(argc, argv, {"-o", "--output", "--dpi"}, kPaintUsage);
  if (args.positional.size() != 1) throw UsageError{"paint takes one design file"};
  const std::string out = output_path(args, "paint needs -o OUT.json");
  popup::PaintOptions options;
  if (args.flags.count("--dpi")) options.dpi = whole_number("--dpi", args.flags.at("--dpi"), 10, 1200);

  popup::Design design = popup::read_design(args.positional[0]);
  if (!design.source || !design.target)
    throw popup::Error(args.positional[0] + ": the design has no pictures to paint from (popup-book solve makes one)");
  const std::filesystem::path design_dir = std::filesystem::absolute(args.positional[0]).parent_path();
  const popup::Pattern source = placed_picture(*design.source, design_dir);
  const popup::Pattern target = placed_picture(*design.target, design_dir);
  const std::vector<popup::FaceTexture> faces = popup::paint_faces(design.mechanism, source, target, options);

  const std::filesystem::path out_path = std::filesystem::absolute(out);
  const std::string folder_name = out_path.stem().string() + "_textures";
  const std::filesystem::path folder = out_path.parent_path() / folder_name;
  std::filesystem::create_directories(folder);
  design.textures = nlohmann::json::array();
  for (const popup::FaceTexture& f : faces) {
    const std::string name = "patch" + std::to_string(f.patch) + (f.face > 0 ? "_front.png" : "_back.png");
    if (!cv::imwrite((folder / name).string(), f.image))
      throw popup::Error("cannot write texture '" + (folder / name).string() + "'");
    design.textures.push_back({{"patch", f.patch},
                               {"face", f.face > 0 ? "front" : "back"},
                               {"path", folder_name + "/" + name},
                               {"origin", {f.origin_mm.x(), f.origin_mm.y()}},
                               {"size", {f.image.cols * f.mm_per_px, f.image.rows * f.mm_per_px}}});
  }
  const popup::FaceTexture page =
      popup::paint_page(design.mechanism, source, target, design.page_width_mm, design.page_height_mm, options);
  if (!cv::imwrite((folder / "page.png").string(), page.image))
    throw popup::Error("cannot write texture '" + (folder / "page.png").string() + "'");
  design.textures.push_back({{"patch", nullptr},
                             {"face", "front"},
                             {"path", folder_name + "/page.png"},
                             {"origin", {page.origin_mm.x(), page.origin_mm.y()}},
                             {"size", {page.image.cols * page.mm_per_px, page.image.rows * page.mm_per_px}}});
  popup::write_design(design, out);
  std::cout << "wrote " << out << " and " << faces.size() << " face textures and the page's at " << options.dpi
            << " dpi in " << folder.string() << "\n";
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
