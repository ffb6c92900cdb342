#include "lightfield/vertex_table.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <thread>
#include <vector>

namespace rayspace::lightfield {
namespace {

using Table = VertexTable<int>;

Table::Key KeyOf(double v) { return {v, 1, 2, 3, 4, 5}; }

TEST(VertexTable, ComputesEachKeyOnceUntilCleared) {
  Table table;
  int calls = 0;
  auto make = [&](int value) {
    return [&calls, value] {
      ++calls;
      return value;
    };
  };
  EXPECT_EQ(table.Get(KeyOf(0.5), make(7)), 7);
  EXPECT_EQ(table.Get(KeyOf(0.5), make(8)), 7);  // kept: make is not called
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(table.Get(KeyOf(0.25), make(9)), 9);
  EXPECT_EQ(calls, 2);
  table.Clear();
  EXPECT_EQ(table.Get(KeyOf(0.5), make(10)), 10);
  EXPECT_EQ(calls, 3);
}

// Keys are bit patterns: -0 and +0 are two rays, a NaN key is found again.
TEST(VertexTable, KeysCompareBitForBit) {
  Table table;
  EXPECT_EQ(table.Get(KeyOf(0.0), [] { return 1; }), 1);
  EXPECT_EQ(table.Get(KeyOf(-0.0), [] { return 2; }), 2);
  EXPECT_EQ(table.Get(KeyOf(0.0), [] { return 3; }), 1);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(table.Get(KeyOf(nan), [] { return 4; }), 4);
  EXPECT_EQ(table.Get(KeyOf(nan), [] { return 5; }), 4);
  // The next representable key is another ray.
  EXPECT_EQ(table.Get(KeyOf(std::nextafter(0.5, 1.0)), [] { return 6; }), 6);
}

// More keys than the table holds, from two threads: every answer is its key's.
TEST(VertexTable, ManyKeysFromTwoThreadsGiveTheirOwnEntries) {
  Table table;
  constexpr int kKeys = 100000;  // over the 16 x 4096 the shards hold
  auto run = [&](bool reversed, int* wrong) {
    for (int n = 0; n < kKeys; ++n) {
      const int i = reversed ? kKeys - 1 - n : n;
      if (table.Get(KeyOf(i), [i] { return i; }) != i) ++*wrong;
      if (table.Get(KeyOf(i / 2), [i] { return i / 2; }) != i / 2) ++*wrong;
    }
  };
  int wrong_forward = 0, wrong_backward = 0;
  std::thread other(run, true, &wrong_backward);
  run(false, &wrong_forward);
  other.join();
  EXPECT_EQ(wrong_forward, 0);
  EXPECT_EQ(wrong_backward, 0);
}

}  // namespace
}  // namespace rayspace::lightfield
