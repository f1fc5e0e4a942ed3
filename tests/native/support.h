// Shared helpers for the native tests: the shipped example designs.
#pragma once

#include <functional>
#include <unistd.h>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "popup/design_file.h"
#include "popup/error.h"

namespace popup::testing {

// A temporary path of this test's own: CTest runs tests in parallel
// processes, which must not write each other's files.
inline std::string temp_path(const std::string& name) {
  const ::testing::TestInfo* test = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string tag = test ? std::string(test->test_suite_name()) + "." + test->name() : "global";
  for (char& c : tag)
    if (c == '/') c = '_';
  return ::testing::TempDir() + "/popup_" + std::to_string(::getpid()) + "_" + tag + "_" + name;
}

inline std::string example_path(const std::string& name) {
  return std::string(POPUP_SOURCE_DIR) + "/blend_samples/designs/" + name + ".json";
}
inline std::string fixture_path(const std::string& name) {
  return std::string(POPUP_SOURCE_DIR) + "/tests/fixtures/designs/" + name + ".json";
}
inline Design example(const std::string& name) { return read_design(example_path(name)); }

// Every hand-built example: each kind of node and linkage.
inline const std::vector<std::string>& example_names() {
  static const std::vector<std::string> names{
      "pm_root",          "vm_root",          "pm_on_pm_inner",        "pm_on_pm_supplemental",
      "pm_on_pm_opposite", "vm_on_pm_inner",  "vm_on_pm_supplemental", "vm_on_pm_opposite",
      "pm_on_vm_inner",   "pm_on_vm_supplemental", "pm_on_vm_opposite", "sm_on_pm",
      "sm_on_vm",         "ep_on_pm",         "ep_on_vm",              "five_mechanisms",
      "figure9"};
  return names;
}

// The message of the popup::Error that `statement` throws ("" when none).
template <typename F>
std::string error_message(F statement) {
  try {
    statement();
  } catch (const Error& error) {
    return error.what();
  }
  return "";
}

// A 200 x 200 px picture that covers [-100, 100] mm on a 210 mm page with a
// 5 mm margin (1 mm per px), opaque where `inside` holds at the pixel
// centre, coloured by `colour` (RGB 0..255) there; written to a temporary file.
inline std::string write_picture(const std::string& name, const std::function<bool(double, double)>& inside,
                                 const std::function<cv::Vec3b(double, double)>& colour = [](double, double) {
                                   return cv::Vec3b(200, 90, 40);
                                 }) {
  cv::Mat image(200, 200, CV_8UC4, cv::Scalar(0, 0, 0, 0));
  for (int row = 0; row < 200; ++row)
    for (int col = 0; col < 200; ++col) {
      const double x = col + 0.5 - 100.0, y = 100.0 - (row + 0.5);
      if (!inside(x, y)) continue;
      const cv::Vec3b rgb = colour(x, y);
      image.at<cv::Vec4b>(row, col) = cv::Vec4b(rgb[2], rgb[1], rgb[0], 255);
    }
  const std::string path = temp_path(name + ".png");
  cv::imwrite(path, image);
  return path;
}

// The patch of a node by its index T1..T4 (0 for EP and slide patches).
inline const Patch& patch_of(const Mechanism& m, int node, int index) {
  for (const Patch& p : m.patches)
    if (p.node == node && p.index == index) return p;
  throw Error("no such patch");
}

}  // namespace popup::testing
