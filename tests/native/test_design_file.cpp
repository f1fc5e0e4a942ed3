// The design file: round trip, and every kind of bad file refused with a
// message saying what is wrong and where.
#include <gtest/gtest.h>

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
  expect_refused(j, "page: width and height must be positive");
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
  expect_refused(j, "textures[0].patch: is not a patch of this design");
  j["textures"][0]["patch"] = 1;
  j["textures"][0]["face"] = "side";
  expect_refused(j, "textures[0].face");
  j = good;
  j["patterns"] = {{"source", {{"path", "a.png"}, {"bounds", {1, 0, 0, 1}}}}};
  expect_refused(j, "patterns.source.bounds: needs xmin < xmax");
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
