#include "popup/option_table.h"

#include <cmath>
#include <sstream>

#include "popup/blueprint.h"
#include "popup/error.h"
#include "popup/painting.h"
#include "popup/pattern.h"
#include "popup/solver.h"

namespace popup {

const char* to_string(OptionType type) {
  switch (type) {
    case OptionType::Int: return "int";
    case OptionType::Float: return "float";
    case OptionType::Bool: return "bool";
    case OptionType::Choice: return "choice";
  }
  return "?";
}

namespace {

OptionSpec number(OptionType type, const char* name, const char* command, const char* flag, double value, double lo,
                  double hi, const char* unit, const char* label, const char* help) {
  OptionSpec s;
  s.name = name, s.command = command, s.flag = flag, s.type = type;
  s.default_value = value, s.min = lo, s.max = hi;
  s.unit = unit, s.label = label, s.help = help;
  return s;
}

OptionSpec toggle(const char* name, const char* command, const char* flag, bool value, const char* label,
                  const char* help) {
  return number(OptionType::Bool, name, command, flag, value ? 1.0 : 0.0, 0.0, 1.0, "", label, help);
}

OptionSpec choice(const char* name, const char* command, const char* flag, const std::string& value,
                  std::vector<std::string> choices, const char* label, const char* help) {
  OptionSpec s = number(OptionType::Choice, name, command, flag, 0.0, 0.0, 0.0, "", label, help);
  s.default_choice = value;
  s.choices = std::move(choices);
  return s;
}

std::vector<OptionSpec> make_table() {
  const SolveOptions solve;
  const PageOptions page;
  const PaintOptions paint;
  const BlueprintOptions blueprint;
  const OptionType Int = OptionType::Int, Float = OptionType::Float;
  return {
      choice("preset", "solve", "--preset", to_string(solve.preset), {"fast", "paper"}, "Preset",
             "fast grows the linkage tree one node at a time; paper is the published search (slow)"),
      number(Int, "seed", "solve", "--seed", static_cast<double>(solve.seed), 0, 2147483647, "", "Seed",
             "Random seed: the same seed gives the same design"),
      number(Int, "max_mechanisms", "solve", "--max-mechanisms", solve.max_mechanisms, 1, 5, "", "Max Mechanisms",
             "The most basic mechanisms (parallel, V-fold, slide) in the design"),
      number(Int, "max_extended", "solve", "--max-extended", solve.max_extended, 0, 12, "", "Max Extended Patches",
             "The most extended patches (pieces glued onto a mechanism to cover more of the pictures)"),
      toggle("ground_collision", "solve", "--ground-collision", solve.ground_collision, "Ground Collision",
             "The page is an obstacle: nothing may swing below it, as for a pop-up glued into a book"),
      number(Float, "page_width", "solve", "--page-size", page.width_mm, 50, 1000, "mm", "Page Width",
             "Width of the page the pop-up is glued on"),
      number(Float, "page_height", "solve", "--page-size", page.height_mm, 50, 1000, "mm", "Page Height",
             "Height of the page the pop-up is glued on"),
      number(Int, "threads", "solve", "--threads", solve.threads, 0, 256, "", "Threads",
             "Worker threads for the search; 0 uses every core (the design does not depend on it)"),
      choice("device", "solve", "--device", to_string(solve.device), {"auto", "cpu", "cuda"}, "Device",
             "Where the search is evaluated: cuda on an NVIDIA GPU, cpu on every core, auto the GPU for the "
             "paper preset where one can be used"),
      number(Float, "time_limit", "solve", "--time-limit", solve.time_limit_s, 0, 1e6, "s", "Time Limit",
             "Stop the search after this long, keeping the best design so far; 0: no limit"),
      number(Int, "alternatives", "solve", "--alternatives", solve.alternatives, 1, 20, "", "Ranked Designs",
             "How many designs the solve keeps, best first"),
      number(Float, "target_shift", "solve", "--target-shift", solve.target_shift_mm, 0, 10,
             "mm", "Target Shift",
             "How far the fast preset may move the target picture from the page's centre so that the pop-up shows it "
             "better; 0 keeps it centred"),
      toggle("refine", "solve", "--refine", true, "Refine",
             "Cut away the paper that lies outside both pictures (keeping strips along hinges and glue)"),
      number(Int, "dpi", "paint", "--dpi", paint.dpi, 10, 1200, "dpi", "Texture Resolution",
             "Dots per inch of the painted faces (300 for print, less for a quick preview)"),
      choice("redundant_paint", "paint", "--redundant-paint", to_string(paint.redundant), {"average", "page"},
             "Redundant Paint",
             "Colour of paper that no picture covers: the page's own colour, so that it blends into the page, "
             "or the average of the two pictures (as published)"),
      choice("paper", "blueprint", "--paper", to_string(blueprint.paper), {"a4", "letter"}, "Paper",
             "The sheets the blueprint is printed on"),
      number(Int, "blueprint_dpi", "blueprint", "--dpi", blueprint.dpi, 30, 1200, "dpi", "Print Resolution",
             "Printed textures are resampled to at most this many dots per inch"),
  };
}

std::string format_bound(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

}  // namespace

const std::vector<OptionSpec>& option_table() {
  static const std::vector<OptionSpec> table = make_table();
  return table;
}

const OptionSpec& option_spec(const std::string& name) {
  for (const OptionSpec& s : option_table())
    if (s.name == name) return s;
  throw Error("no option named '" + name + "'");
}

void require_in_range(const std::string& name, double value) {
  const OptionSpec& s = option_spec(name);
  if (!(std::isfinite(value) && value >= s.min && value <= s.max))
    throw Error(s.label + (s.unit.empty() ? "" : " (" + s.unit + ")") + " must be from " + format_bound(s.min) +
                " to " + format_bound(s.max) + ", not " + format_bound(value));
}

}  // namespace popup
