// Output files: whole or not at all, and paths refused before any work with
// the operating system's reason.
#include "popup/output_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "popup/error.h"
#include "support.h"

namespace popup {
namespace {

namespace fs = std::filesystem;

std::string contents(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Names in `folder` other than `keep`: what a write left behind.
std::vector<std::string> others(const std::string& folder, const std::string& keep) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(folder))
    if (entry.path().filename() != keep) names.push_back(entry.path().filename().string());
  return names;
}

struct OutputFileTest : ::testing::Test {
  void SetUp() override {
    folder = testing::temp_path("out");
    fs::remove_all(folder);
    fs::create_directories(folder);
    target = folder + "/design.json";
  }
  void TearDown() override { fs::remove_all(folder); }
  std::string folder, target;
};

TEST_F(OutputFileTest, ReplacesTheTargetOnlyOnCommit) {
  write_output_file(target, "design file", "old");
  {
    OutputFile file(target, "design file");
    file.write("new, half");
    EXPECT_EQ(contents(target), "old");  // the previous file stays while the new one is written
    EXPECT_EQ(others(folder, "design.json").size(), 1u);  // beside it, hidden, marked partial
    EXPECT_EQ(others(folder, "design.json")[0].rfind(".design.json.", 0), 0u);
  }  // abandoned (an error, an exception): the old file is as it was, the partial one gone
  EXPECT_EQ(contents(target), "old");
  EXPECT_TRUE(others(folder, "design.json").empty());

  OutputFile file(target, "design file");
  file.write("new");
  file.commit();
  EXPECT_EQ(contents(target), "new");
  EXPECT_TRUE(others(folder, "design.json").empty());
}

TEST_F(OutputFileTest, RemovePartialOutputsDeletesWritesInProgress) {
  OutputFile file(target, "design file");
  file.write("half");
  ASSERT_EQ(others(folder, "").size(), 1u);
  remove_partial_outputs();  // what the command line's signal handler does
  EXPECT_TRUE(others(folder, "").empty());
}

TEST_F(OutputFileTest, BadPathsAreRefusedWithTheReason) {
  auto refusal = [](const std::string& path) { return testing::error_message([&] { check_output_path(path, "PDF"); }); };
  EXPECT_EQ(refusal(""), "the PDF needs a file name, not an empty one");
  EXPECT_EQ(refusal(folder), "'" + folder + "' is a folder; give the PDF a file name in it");
  EXPECT_EQ(refusal(folder + "/missing/x.pdf"),
            "cannot write the PDF '" + folder + "/missing/x.pdf': the folder '" + folder + "/missing' does not exist (create it first)");
  write_output_file(target, "design file", "{}");
  EXPECT_EQ(refusal(target + "/x.pdf"),
            "cannot write the PDF '" + target + "/x.pdf': '" + target + "' is not a folder");
  // What the operating system says, where it refuses (as root permissions do not, /proc does).
  EXPECT_EQ(refusal("/proc/x.pdf"), "cannot write the PDF '/proc/x.pdf': cannot create a file in '/proc': No such file or directory");
  EXPECT_NO_THROW(check_output_path(folder + "/fine.pdf", "PDF"));
  EXPECT_EQ(others(folder, "design.json").size(), 0u);  // checking leaves nothing behind
}

}  // namespace
}  // namespace popup
