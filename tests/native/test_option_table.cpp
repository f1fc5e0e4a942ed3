// The option table the front ends read: its defaults are the option
// structs' own, and its ranges are the ones the solver accepts.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "popup/blueprint.h"
#include "popup/error.h"
#include "popup/option_table.h"
#include "popup/painting.h"
#include "popup/pattern.h"
#include "popup/solver.h"
#include "support.h"

namespace popup {
namespace {

TEST(OptionTable, DefaultsAreTheOptionStructs) {
  const SolveOptions solve;
  EXPECT_EQ(option_spec("max_mechanisms").default_value, solve.max_mechanisms);
  EXPECT_EQ(option_spec("max_extended").default_value, solve.max_extended);
  EXPECT_EQ(option_spec("ground_collision").default_value, solve.ground_collision ? 1.0 : 0.0);
  EXPECT_EQ(option_spec("alternatives").default_value, solve.alternatives);
  EXPECT_EQ(option_spec("preset").default_choice, to_string(solve.preset));
  EXPECT_EQ(option_spec("page_width").default_value, PageOptions{}.width_mm);
  EXPECT_EQ(option_spec("dpi").default_value, PaintOptions{}.dpi);
  EXPECT_EQ(option_spec("paper").default_choice, to_string(BlueprintOptions{}.paper));
}

TEST(OptionTable, EveryOptionIsDescribedOnce) {
  std::set<std::string> names;
  for (const OptionSpec& s : option_table()) {
    EXPECT_TRUE(names.insert(s.name).second) << s.name;
    EXPECT_FALSE(s.label.empty()) << s.name;
    EXPECT_FALSE(s.help.empty()) << s.name;
    EXPECT_EQ(s.flag.rfind("--", 0), 0u) << s.name;
    if (s.type == OptionType::Choice) {
      EXPECT_NE(std::find(s.choices.begin(), s.choices.end(), s.default_choice), s.choices.end()) << s.name;
    } else {
      EXPECT_LE(s.min, s.default_value) << s.name;
      EXPECT_LE(s.default_value, s.max) << s.name;
    }
  }
  EXPECT_THROW(option_spec("frobnicate"), Error);
}

// The solver accepts each table range's ends and refuses just beyond them.
TEST(OptionTable, RangesAreTheSolversOwn) {
  struct Field {
    const char* name;
    int SolveOptions::*field;
  };
  for (const Field& f : {Field{"max_mechanisms", &SolveOptions::max_mechanisms},
                         Field{"max_extended", &SolveOptions::max_extended}, Field{"threads", &SolveOptions::threads},
                         Field{"alternatives", &SolveOptions::alternatives}}) {
    const OptionSpec& s = option_spec(f.name);
    SolveOptions o;
    for (double v : {s.min, s.max}) {
      o.*f.field = static_cast<int>(v);
      EXPECT_NO_THROW(o.validate()) << f.name << " " << v;
    }
    for (double v : {s.min - 1, s.max + 1}) {
      o.*f.field = static_cast<int>(v);
      const std::string message = testing::error_message([&] { o.validate(); });
      EXPECT_NE(message.find(s.label), std::string::npos) << message;
    }
  }
  EXPECT_THROW(require_in_range("dpi", 5), Error);
  EXPECT_NO_THROW(require_in_range("dpi", 150));
}

}  // namespace
}  // namespace popup
