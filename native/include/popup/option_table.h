// The options every front end exposes (the command line's solve, paint and
// blueprint, the headless job, the Blender panel): name, flag, type,
// default, range or choices, unit, label and help, in one table, so that the
// same pictures and settings give the same design wherever they are set.
// The defaults are those of the option structs (SolveOptions, PageOptions,
// PaintOptions, BlueprintOptions); the ranges are the ones they accept.
#pragma once

#include <string>
#include <vector>

namespace popup {

enum class OptionType { Int, Float, Bool, Choice };
const char* to_string(OptionType type);  // "int", "float", "bool", "choice"

struct OptionSpec {
  std::string name;     // the keyword in Python and the Blender property: "max_mechanisms"
  std::string command;  // the popup-book command it belongs to: "solve", "paint" or "blueprint"
  // The command-line flag. A Bool is on by default or not; "--no-" + the flag
  // after its dashes turns it off. page_width and page_height share one
  // "--page-size WxH".
  std::string flag;
  OptionType type = OptionType::Float;
  double default_value = 0.0;  // Int, Float, Bool (0 or 1)
  std::string default_choice;  // Choice
  double min = 0.0, max = 0.0;  // Int and Float, both inclusive
  std::vector<std::string> choices;
  std::string unit;   // "mm", "s", "dpi" or empty
  std::string label;  // Title Case, without the unit
  std::string help;   // one sentence for a tooltip or --help
};

const std::vector<OptionSpec>& option_table();

// Throws popup::Error for a name not in the table.
const OptionSpec& option_spec(const std::string& name);

// Throws popup::Error, naming the option by its label and its range, when
// `value` lies outside [min, max] (or is not finite).
void require_in_range(const std::string& name, double value);

}  // namespace popup
