// io/atomic_file.h: the registry of in-flight temporaries (what the signal
// handler removes), folders a run creates, and outputs committed together.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "base/error.h"
#include "io/atomic_file.h"

namespace rayspace::io {
namespace {

namespace fs = std::filesystem;

class TemporariesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rayspace_temporaries_test_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(TemporariesTest, RegisteredFilesAndTreesAreRemovedAndOthersKept) {
  const fs::path file = dir_ / ".out.tmp1_0.png", tree = dir_ / ".frames.partial-1";
  const fs::path keep = dir_ / "keep.txt";
  InterruptCleanup file_cleanup(file, InterruptCleanup::Kind::kFile);
  InterruptCleanup tree_cleanup(tree, InterruptCleanup::Kind::kTree);
  std::ofstream(file) << "half";
  fs::create_directories(tree / "a/b/c");
  for (int i = 0; i < 300; ++i) std::ofstream(tree / ("f" + std::to_string(i))) << i;
  std::ofstream(tree / "a/b/c/deep") << "x";
  std::ofstream(keep) << "keep";
  RemoveRegisteredTemporaries();
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(tree));
  EXPECT_TRUE(fs::exists(keep));
}

TEST_F(TemporariesTest, UnregisteredPathsSurvive) {
  const fs::path file = dir_ / "done.png";
  { InterruptCleanup cleanup(file, InterruptCleanup::Kind::kFile); }
  std::ofstream(file) << "complete";
  RemoveRegisteredTemporaries();
  EXPECT_TRUE(fs::exists(file));
}

TEST_F(TemporariesTest, OwnedDirectoryRemovesOnlyWhatItCreated) {
  {
    OwnedDirectory owned(dir_ / "new/deeper");
    std::ofstream(dir_ / "new/deeper/x") << "x";
  }
  EXPECT_FALSE(fs::exists(dir_ / "new"));
  {
    OwnedDirectory owned(dir_ / "kept");
    owned.Commit();
  }
  EXPECT_TRUE(fs::is_directory(dir_ / "kept"));
  std::ofstream(dir_ / "kept/earlier") << "e";
  { OwnedDirectory owned(dir_ / "kept"); }  // existed: used, never removed
  EXPECT_TRUE(fs::exists(dir_ / "kept/earlier"));
}

TEST_F(TemporariesTest, OutputGroupCommitsAllOrLeavesEveryDestination) {
  std::ofstream(dir_ / "a.txt") << "old a";
  {
    OutputGroup outputs;
    std::ofstream(outputs.Staged(dir_ / "a.txt")) << "new a";
    const fs::path b = outputs.Staged(dir_ / "b.txt");
    EXPECT_EQ(b.extension(), ".txt");
    std::ofstream(b) << "new b";
  }  // not committed
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
  {
    OutputGroup outputs;
    std::ofstream(outputs.Staged(dir_ / "a.txt")) << "new a";
    std::ofstream(outputs.Staged(dir_ / "b.txt")) << "new b";
    outputs.Commit();
  }
  std::string a;
  std::getline(std::ifstream(dir_ / "a.txt"), a);
  EXPECT_EQ(a, "new a");
  EXPECT_TRUE(fs::exists(dir_ / "b.txt"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 2);
  fs::create_directories(dir_ / "c.png");
  OutputGroup outputs;
  EXPECT_THROW(outputs.Staged(dir_ / "c.png"), InputError);
}

}  // namespace
}  // namespace rayspace::io
