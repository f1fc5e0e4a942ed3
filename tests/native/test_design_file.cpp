// The design file: round trip, and every kind of bad file refused with a
// message saying what is wrong and where.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "popup/error.h"
#include "support.h"

namespace popup {
namespace {

using nlohmann::json;

json simulated(const std::string& name) {
  Design d = testing::example(name);
  simulate(d);
  return to_json(d);
}

void expect_refused(const json& j, const std::string& fragment) {
  const std::string message = testing::error_message([&] { design_from_json(j, "test.json"); });
  EXPECT_NE(message.find(fragment), std::string::npos) << "wanted: " << fragment << "\ngot: " << message;
  EXPECT_EQ(message.rfind("test.json: ", 0), 0u) << message;
}

TEST(DesignFile, RoundTripKeepsEverything) {
  for (const std::string& name : testing::example_names()) {
    const json j = simulated(name);
    const Design back = design_from_json(j);
    EXPECT_EQ(to_json(back), j) << name;
    EXPECT_GE(back.motion.t.size(), 64u);
    EXPECT_EQ(back.motion.poses.front().size(), back.mechanism.patches.size());
  }
}

TEST(DesignFile, WritesTheContract) {
  const json j = simulated("sm_on_pm");
  EXPECT_EQ(j["format"], "popup-book/design");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["units"], "mm");
  EXPECT_TRUE(j["options"]["ground_collision"].is_boolean());
  EXPECT_EQ(j["slits"].size(), 1u);
  EXPECT_EQ(j["patches"][0]["role"], "ground");
  for (const json& p : j["patches"]) {
    std::vector<Vec2> poly;
    for (const json& v : p["polygon"]) poly.emplace_back(v[0].get<double>(), v[1].get<double>());
    EXPECT_GT(signed_area(poly), 0.0);
  }
  for (const json& pose : j["motion"]["poses"][0]) {
    for (int k = 0; k < 16; ++k) EXPECT_NEAR(pose[k].get<double>(), k % 5 == 0 ? 1.0 : 0.0, 1e-12);
  }
}

TEST(DesignFile, FileOnDiskRoundTrip) {
  Design d = testing::example("figure9");
  simulate(d);
  const std::string path = testing::temp_path("figure9_roundtrip.json");
  write_design(d, path);
  const Design back = read_design(path);
  EXPECT_EQ(to_json(back), to_json(d));
  EXPECT_THROW(read_design(::testing::TempDir() + "/no_such_design.json"), Error);
  std::ofstream(path) << "{ not json";
  EXPECT_NE(testing::error_message([&] { read_design(path); }).find("not valid JSON"), std::string::npos);
}

TEST(DesignFile, BadFilesAreRefusedSayingWhere) {
  const json good = simulated("pm_on_pm_inner");
  json j = good;
  j["format"] = "something/else";
  expect_refused(j, "format: is not \"popup-book/design\"");
  j = good;
  j["version"] = 2;
  expect_refused(j, "newer popup-book");
  j = good;
  j["units"] = "inch";
  expect_refused(j, "units");
  j = good;
  j.erase("page");
  expect_refused(j, "missing \"page\"");
  j = good;
  j["page"]["width"] = -3;
  expect_refused(j, "page.width: must be from 50 to 1000 mm, not -3");
  j = good;
  j.erase("linkage_tree");
  expect_refused(j, "missing \"linkage_tree\"");
  j = good;
  j["linkage_tree"]["nodes"][1]["type"] = "XM";
  expect_refused(j, "linkage_tree.nodes[1]: unknown node type 'XM'");
  j = good;
  j["linkage_tree"]["nodes"][1]["parameters"].erase(0);
  expect_refused(j, "node 1 (PM): expected 10 parameters, got 9");
  j = good;
  j["linkage_tree"]["nodes"][0]["parameters"][2] = "thirty";
  expect_refused(j, "linkage_tree.nodes[0].parameters[2]: expected a number");
  j = good;
  j["patches"][3]["polygon"][1][0] = j["patches"][3]["polygon"][1][0].get<double>() + 1.0;
  expect_refused(j, "patches[3].polygon[1]: does not match");
  j = good;
  j["patches"].erase(2);
  expect_refused(j, "patches: holds");
  j = good;
  j["hinges"][0]["patches"][1] = 7;
  expect_refused(j, "hinges[0].patches");
  j = good;
  j["motion"]["poses"][5][2][0] = 2.0;
  expect_refused(j, "motion.poses[5][2]: is not a rigid transform");
  j = good;
  j["motion"]["poses"][40][2][3] = j["motion"]["poses"][40][2][3].get<double>() + 5.0;  // rigid, but off its hinges
  expect_refused(j, "motion.poses[40][2]: is not the pose the linkage tree gives");
  j = good;
  j["motion"]["poses"][5].erase(0);
  expect_refused(j, "motion.poses[5]: has");
  j = good;
  j["motion"]["t"][3] = j["motion"]["t"][2];
  expect_refused(j, "motion.t[3]: t must increase");
  j = good;
  j["motion"]["t"] = json::array({0.0, 1.0});
  expect_refused(j, "at least 64 samples");
  j = good;
  j["energy"] = {{"E", 1.0}};
  expect_refused(j, "energy: missing \"Ec\"");
  j = good;
  j["options"]["ground_collision"] = "yes";
  expect_refused(j, "options.ground_collision: expected true or false");
  j = good;
  j["textures"] = json::array({{{"patch", 99}, {"face", "front"}, {"path", "t.png"}, {"origin", {0, 0}}, {"size", {1, 1}}}});
  expect_refused(j, "textures[0].patch: must be from 0 to 11, not 99");
  j["textures"][0]["patch"] = 1;
  j["textures"][0]["face"] = "side";
  expect_refused(j, "textures[0].face");
  j = good;
  j["patterns"] = {{"source", {{"path", "a.png"}, {"bounds", {1, 0, 0, 1}}}}};
  expect_refused(j, "patterns.source.bounds: needs xmin < xmax");
}

// Every number is held to the range the model honours: nothing wraps, nothing
// lies kilometres away, the tree is no larger than solve makes.
TEST(DesignFile, NumbersOutsideTheModelsRangesAreRefused) {
  const json good = simulated("sm_on_pm");
  json j = good;
  j["linkage_tree"]["nodes"][1]["parent"] = 4294967296LL;  // 2^32: read as 32 bits it was 0
  expect_refused(j, "linkage_tree.nodes[1].parent: must be from 0 to 0, not 4294967296");
  j = good;
  j["linkage_tree"]["nodes"][1]["host_patch"] = 4294967298LL;  // 2^32 + 2 was 2
  expect_refused(j, "linkage_tree.nodes[1].host_patch: must be from 1 to 4, not 4294967298");
  j = good;
  j["linkage_tree"]["nodes"][1]["host_patch"] = 18446744073709551615ULL;
  expect_refused(j, "host_patch: must be from 1 to 4, not 18446744073709551615");
  j = good;
  j["version"] = 4294967297LL;  // 2^32 + 1 was 1
  expect_refused(j, "version: is 4294967297; this popup-book reads version 1");
  for (double side : {1e300, 1e-300, 1.0}) {
    j = good;
    j["page"]["height"] = side;
    expect_refused(j, "page.height: must be from 50 to 1000 mm");
  }
  j = good;
  j["slits"][0]["line"][1][0] = j["slits"][0]["line"][1][0].get<double>() + 1000.0;
  expect_refused(j, "slits[0].line[1]: does not match the linkage tree");
  j = good;
  j["linkage_tree"]["nodes"][0]["parameters"][4] = 1e9;
  expect_refused(j, "linkage_tree.nodes[0].parameters[4]: must be from -2000 to 2000 (mm or degrees), not 1e+09");
  j = good;
  j["linkage_tree"]["pull_tab"]["width"] = 0;
  expect_refused(j, "linkage_tree.pull_tab.width: must be from 1 to 1000 mm");
  j = good;
  j["motion"]["t"][1] = 7.0;
  expect_refused(j, "motion.t[1]: must be from 0 to 1, not 7");
  j = good;
  j["textures"] = json::array({{{"patch", 1}, {"face", "front"}, {"path", "t.png"}, {"origin", {0, 0}}, {"size", {1e9, 1}}}});
  expect_refused(j, "textures[0].size[0]: must be from -2000 to 2000");
  j["textures"][0]["size"] = {1500, 10};
  j["textures"][0]["origin"] = {1000, 0};
  expect_refused(j, "textures[0].size: reaches past 2000 mm from the page centre");

  // A tree larger than solve designs: 69 nodes, where 17 is the most.
  j = good;
  json& nodes = j["linkage_tree"]["nodes"];
  while (nodes.size() < 69) {
    json ep = {{"id", nodes.size()}, {"type", "EP"}, {"parent", 0}, {"linkage", "extended"}, {"host_patch", 1},
               {"parameters", {0, 0, 10, 0, 0, 10}}};
    nodes.push_back(ep);
  }
  expect_refused(j, "linkage_tree.nodes: holds 69 nodes; a design has at most 17 (5 mechanisms and 12 extended patches)");
  nodes.erase(nodes.begin() + 15, nodes.end());  // 2 mechanisms and 13 extended patches
  expect_refused(j, "linkage_tree.nodes: holds 2 mechanisms and 13 extended patches; at most 5 and 12");
}

// The text is checked before it is parsed: what would overflow the stack or
// be echoed in full is refused with its line and column.
TEST(DesignFile, HostileTextIsRefusedBeforeParsing) {
  auto refusal = [](const std::string& text) {
    return testing::error_message([&] { parse_design_text(text, "hostile.json"); });
  };
  // Nested 100,000 deep: copying such a tree recursed until the stack ran out.
  EXPECT_EQ(refusal("{\"a\":\n" + std::string(100000, '[') + std::string(100000, ']') + "}"),
            "hostile.json: line 2, column 64: arrays and objects nest deeper than 64 levels; a design file nests "
            "far less (is this a design file?)");
  // Brackets inside strings are no nesting.
  EXPECT_NO_THROW(parse_design_text("{\"a\": \"" + std::string(1000, '[') + "\\\"\"}", "strings.json"));
  EXPECT_EQ(refusal("{\"page\": {\"width\": 1e400}}"),
            "hostile.json: line 1, column 20: the number 1e400 is beyond what a double holds (about 1.8e308)");
  EXPECT_EQ(refusal("[-1e309]"), "hostile.json: line 1, column 2: the number -1e309 is beyond what a double holds (about 1.8e308)");
  EXPECT_NO_THROW(parse_design_text("[1e-400]", "underflow.json"));  // becomes 0: harmless
  const std::string message = refusal("[" + std::string(100000, '7') + "]");
  EXPECT_EQ(message, "hostile.json: line 1, column 2: a number 100000 characters long (777777777777...); at most 64");
  // The parser's own message, short, without its exception's name.
  const std::string broken = refusal("{\"a\": tru" + std::string(5000, 'e') + "}");
  EXPECT_EQ(broken.rfind("hostile.json: not valid JSON (parse error at line 1", 0), 0u) << broken;
  EXPECT_LT(broken.size(), 300u);
  EXPECT_EQ(broken.find("json.exception"), std::string::npos);
}

TEST(DesignFile, ReadingRefusesFoldersAndOversizedFiles) {
  EXPECT_EQ(testing::error_message([] { read_design(::testing::TempDir()); }),
            "'" + ::testing::TempDir() + "' is a folder, not a design file");
  EXPECT_EQ(testing::error_message([] { read_design("/no/such/design.json"); }),
            "cannot read design file '/no/such/design.json': No such file or directory");
  const std::string huge = testing::temp_path("huge.json");
  std::ofstream(huge) << "{}";
  std::filesystem::resize_file(huge, kMaxDesignFileBytes + 1);  // sparse: no disk spent
  EXPECT_EQ(testing::error_message([&] { read_design(huge); }),
            huge + ": 256 MiB is larger than a design file may be (256 MiB)");
  std::filesystem::remove(huge);
}

TEST(DesignFile, InvalidParametersAreRefusedThroughTheTree) {
  json j = simulated("vm_root");
  j["linkage_tree"]["nodes"][0]["parameters"][4] = -50;
  j.erase("patches");
  j.erase("motion");
  j.erase("hinges");
  expect_refused(j, "linkage_tree: linkage tree node 0 (VM): V-fold angles");
}

}  // namespace
}  // namespace popup

namespace popup {
namespace {

// What a design was made with and what the search did are typed, and read
// back as solve wrote them; a hand-built design has neither.
TEST(DesignFile, MadeWithAndSolveSummaryReadBackAsWritten) {
  const std::string path = std::string(POPUP_SOURCE_DIR) + "/blend_samples/car_to_robot/design.json";
  std::ifstream in(path);
  const json raw = json::parse(in);
  const Design solved = read_design(path);
  ASSERT_TRUE(solved.options.search.has_value());
  ASSERT_TRUE(solved.solve.has_value());
  EXPECT_EQ(solved.options.search->seed, raw["options"]["seed"].get<std::uint64_t>());
  EXPECT_EQ(solved.options.ground_collision, raw["options"]["ground_collision"].get<bool>());
  EXPECT_EQ(solved.solve->evaluations, raw["solve"]["evaluations"].get<long long>());
  EXPECT_EQ(solved.solve->configuration, raw["solve"]["configuration"].get<std::string>());
  const json written = to_json(solved);
  EXPECT_EQ(written["options"], raw["options"]);
  EXPECT_EQ(written["solve"], raw["solve"]);

  const Design hand = testing::example("pm_root");
  EXPECT_FALSE(hand.options.search.has_value());
  EXPECT_FALSE(hand.solve.has_value());
  EXPECT_FALSE(to_json(hand).contains("solve"));

  json bad = written;
  bad["options"]["seed"] = -1;
  EXPECT_NE(testing::error_message([&] { design_from_json(bad); }).find("options.seed"), std::string::npos);
  bad = written;
  bad["options"].erase("max_mechanisms");
  EXPECT_NE(testing::error_message([&] { design_from_json(bad); }).find("options: missing \"max_mechanisms\""),
            std::string::npos);
  bad = written;
  bad["solve"]["timed_out"] = "no";
  EXPECT_NE(testing::error_message([&] { design_from_json(bad); }).find("solve.timed_out: expected true or false"),
            std::string::npos);
}

}  // namespace
}  // namespace popup

namespace popup {
namespace {

// The alternatives, textures and refinement are typed too: every design
// stored in the repository (solved, painted, refined, some from before the
// seen areas were recorded) reads, and writes them back as it holds them.
TEST(DesignFile, StoredDesignsWriteBackTheirAlternativesTexturesAndRefinement) {
  namespace fs = std::filesystem;
  int designs = 0, alternatives = 0, textures = 0, refined = 0;
  for (const char* folder : {"/tests/fixtures/designs", "/blend_samples"})
    for (const auto& entry : fs::recursive_directory_iterator(std::string(POPUP_SOURCE_DIR) + folder)) {
      if (entry.path().extension() != ".json") continue;
      std::ifstream in(entry.path());
      const json raw = json::parse(in, nullptr, false);
      if (!raw.is_object() || raw.value("format", "") != "popup-book/design") continue;
      Design design;
      try {
        design = read_design(entry.path().string(), Derived::Recompute);
      } catch (const Error& e) {
        // Fixtures of designs refused for their geometry (test_blueprint.cpp).
        EXPECT_NE(std::string(e.what()).find(": linkage_tree: "), std::string::npos) << e.what();
        continue;
      }
      ++designs;
      const json written = to_json(design);
      for (const char* key : {"alternatives", "textures", "refinement"}) {
        EXPECT_EQ(written.contains(key), raw.contains(key)) << entry.path() << " " << key;
        if (raw.contains(key)) {
          EXPECT_EQ(written[key], raw[key]) << entry.path() << " " << key;
        }
      }
      alternatives += raw.contains("alternatives");
      textures += raw.contains("textures");
      refined += raw.contains("refinement");
    }
  EXPECT_GT(designs, 20);
  EXPECT_GT(alternatives, 0);
  EXPECT_GT(textures, 0);
  EXPECT_GT(refined, 0);
}

// An alternative whose target picture the search placed elsewhere keeps its
// bounds; one without takes the design's (designs from before the shift).
TEST(DesignFile, AnAlternativeKeepsWhereItsTargetPictureLies) {
  const std::string path = std::string(POPUP_SOURCE_DIR) + "/blend_samples/car_to_robot/design.json";
  std::ifstream in(path);
  json raw = json::parse(in);
  ASSERT_GE(raw["alternatives"].size(), 2u);
  raw["alternatives"][0].erase("target_bounds");
  std::vector<double> moved = raw["patterns"]["target"]["bounds"].get<std::vector<double>>();
  moved[0] += 6, moved[2] += 6;
  raw["alternatives"][1]["target_bounds"] = moved;
  const Design design = design_from_json(raw);
  EXPECT_FALSE(design.alternatives[0].target_bounds);
  ASSERT_TRUE(design.alternatives[1].target_bounds);
  EXPECT_DOUBLE_EQ((*design.alternatives[1].target_bounds)[2], moved[2]);
  const json written = to_json(design);
  EXPECT_FALSE(written["alternatives"][0].contains("target_bounds"));
  EXPECT_EQ(written["alternatives"][1]["target_bounds"].get<std::vector<double>>(), moved);
}

TEST(DesignFile, BadAlternativesTexturesAndRefinementAreRefusedWithTheirPlace) {
  const std::string path = std::string(POPUP_SOURCE_DIR) + "/blend_samples/car_to_robot/design.json";
  std::ifstream in(path);
  const json raw = json::parse(in);
  ASSERT_TRUE(raw.contains("alternatives") && raw.contains("refinement"));
  json bad = raw;
  bad["alternatives"][0]["energy"].erase("Ec");
  EXPECT_NE(testing::error_message([&] { design_from_json(bad); }).find("alternatives[0].energy: missing \"Ec\""),
            std::string::npos);
  bad = raw;
  bad["alternatives"][0]["linkage_tree"]["nodes"] = 3;
  EXPECT_NE(testing::error_message([&] { design_from_json(bad); }).find("alternatives[0].linkage_tree.nodes"),
            std::string::npos);
  bad = raw;
  bad["alternatives"][0]["target_bounds"] = {10, 0, -10, 5};
  EXPECT_NE(testing::error_message([&] { design_from_json(bad); })
                .find("alternatives[0].target_bounds: needs xmin < xmax and ymin < ymax"),
            std::string::npos);
  bad["alternatives"][0]["target_bounds"] = {10, 0, 20};
  EXPECT_NE(testing::error_message([&] { design_from_json(bad); }).find("alternatives[0].target_bounds: expected [xmin"),
            std::string::npos);
  bad = raw;
  bad["refinement"]["cropped_patches"] = {999};
  EXPECT_NE(testing::error_message([&] { design_from_json(bad); }).find("refinement.cropped_patches[0]"),
            std::string::npos);
  bad = raw;
  bad["refinement"]["kept_whole"] = {{{"patch", 0}}};
  EXPECT_NE(testing::error_message([&] { design_from_json(bad); }).find("refinement.kept_whole[0]: missing \"why\""),
            std::string::npos);
  bad = raw;
  bad["textures"] = {{{"patch", nullptr}, {"face", "side"}, {"path", "p.png"}, {"origin", {0, 0}}, {"size", {1, 1}}}};
  EXPECT_NE(testing::error_message([&] { design_from_json(bad); }).find("textures[0].face"), std::string::npos);
}

}  // namespace
}  // namespace popup
