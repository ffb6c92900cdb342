// `rayspace depth --part K/N` and `--merge`: the parts, run as separate processes
// into one shared DIR, in any order, merge into the very files of a single run.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>

#include "test_util.h"

namespace rayspace::depth::testing {
namespace {

namespace fs = std::filesystem;

// Every regular file below `dir` (relative path -> bytes).
std::map<std::string, std::string> Tree(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file()) {
      files[fs::relative(entry.path(), dir).string()] = ReadWholeFile(entry.path());
    }
  }
  return files;
}

TEST(DepthParts, PartsInAnyOrderThenMergeEqualOneRunByteForByte) {
  TempDir dir;
  SynthesizeCityFlight(dir / "seq", 160, 120, 7, 10);
  const std::string seq = (dir / "seq" / "views.json").string();
  const std::string parted = (dir / "parted").string();
  ASSERT_EQ(Rayspace(dir, "depth " + seq + " -o " + (dir / "single").string() + " -q").code, 0);

  for (const char* k : {"3", "1"}) {
    const CommandResult part =
        Rayspace(dir, "depth " + seq + " -o " + parted + " --part " + k + "/3 -q");
    ASSERT_EQ(part.code, 0) << part.err;
  }
  // A part still missing: the merge refuses and writes nothing.
  const CommandResult early = Rayspace(dir, "depth " + seq + " -o " + parted + " --merge -q");
  EXPECT_EQ(early.code, 2);
  EXPECT_NE(early.err.find("part 2/3 missing"), std::string::npos) << early.err;
  EXPECT_FALSE(fs::exists(dir / "parted" / "views.json"));
  // A part with other knobs, or of another part count, does not join this run.
  const CommandResult other =
      Rayspace(dir, "depth " + seq + " -o " + parted + " --part 2/3 --window 5 -q");
  EXPECT_EQ(other.code, 2);
  EXPECT_NE(other.err.find("settings"), std::string::npos) << other.err;
  const CommandResult count = Rayspace(dir, "depth " + seq + " -o " + parted + " --part 2/4 -q");
  EXPECT_EQ(count.code, 2);
  EXPECT_NE(count.err.find("parts"), std::string::npos) << count.err;

  ASSERT_EQ(Rayspace(dir, "depth " + seq + " -o " + parted + " --part 2/3 -q").code, 0);
  const CommandResult merge = Rayspace(dir, "depth " + seq + " -o " + parted + " --merge -q");
  ASSERT_EQ(merge.code, 0) << merge.err;

  const auto single = Tree(dir / "single"), merged = Tree(dir / "parted");
  ASSERT_EQ(single.size(), merged.size());
  EXPECT_EQ(single.size(), 2u * 7 + 2);  // depth, confidence, views.json, report.json
  for (const auto& [name, bytes] : single) {
    ASSERT_TRUE(merged.count(name)) << name;
    EXPECT_TRUE(merged.at(name) == bytes) << name << " differs from the single run";
  }
  // A complete DIR takes no more parts.
  const CommandResult after = Rayspace(dir, "depth " + seq + " -o " + parted + " --part 1/3 -q");
  EXPECT_EQ(after.code, 2);
  EXPECT_NE(after.err.find("views.json exists"), std::string::npos) << after.err;
}

TEST(DepthParts, BadPartsAreInputErrors) {
  TempDir dir;
  SynthesizeCityFlight(dir / "seq", 64, 48, 3, 10);
  const std::string seq = (dir / "seq" / "views.json").string();
  for (const char* part : {"0/2", "3/2", "x", "1/4"}) {  // 1/4: more parts than 3 views
    const CommandResult run =
        Rayspace(dir, "depth " + seq + " -o " + (dir / "out").string() + " --part " + part + " -q");
    EXPECT_EQ(run.code, 2) << part;
    EXPECT_NE(run.err.find("--part"), std::string::npos) << part << ": " << run.err;
  }
  EXPECT_FALSE(fs::exists(dir / "out" / "depth"));
  const CommandResult merge =
      Rayspace(dir, "depth " + seq + " -o " + (dir / "none").string() + " --merge -q");
  EXPECT_EQ(merge.code, 2);
  EXPECT_NE(Rayspace(dir, "depth " + seq + " -o x --part 1/2 --merge -q").code, 0);
}

}  // namespace
}  // namespace rayspace::depth::testing
