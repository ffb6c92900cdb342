#include "lightfield/vertex_table.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <thread>
#include <vector>

#include "lightfield/light_field_impl.h"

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
  constexpr int kKeys = 100000;  // over the 65536 a thread holds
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

namespace rayspace::lightfield {
namespace {

// The depth-map vertex key's rounding, against its definition by frexp and ldexp:
// halfway cases, carries into the exponent (and to infinity), the smallest
// normals, subnormals, zeros, infinities and random numbers over the whole range.
TEST(VertexRounding, EqualsTheFrexpFormulaBitForBit) {
  auto reference = [](double v) {
    int e = 0;
    std::frexp(v, &e);
    return std::ldexp(std::round(std::ldexp(v, 24 - e)), e - 24);
  };
  auto bits = [](double v) {
    uint64_t b;
    std::memcpy(&b, &v, sizeof b);
    return b;
  };
  std::vector<double> values = {0.0,
                                -0.0,
                                1.0,
                                -1.0,
                                std::numeric_limits<double>::max(),
                                -std::numeric_limits<double>::max(),
                                std::numeric_limits<double>::min(),
                                std::numeric_limits<double>::denorm_min(),
                                -3 * std::numeric_limits<double>::denorm_min(),
                                std::numeric_limits<double>::infinity(),
                                -std::numeric_limits<double>::infinity(),
                                1 + 0x1p-24,              // halfway: away from zero
                                -(1 + 0x1p-24),           //
                                1 + 0x1p-24 - 0x1p-52,    // just below halfway
                                2 - 0x1p-52,              // rounds up to 2 (carry)
                                std::nextafter(1.0, 0)};  // rounds up to 1
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> exponent(-1070, 1023), mantissa(1, 2);
  for (int i = 0; i < 100000; ++i) {
    const double v = std::ldexp(mantissa(random), static_cast<int>(exponent(random)));
    values.push_back(i % 2 == 0 ? v : -v);
  }
  for (int i = 0; i < 10000; ++i) {  // exact halfway points at random scales
    const double kept = std::ldexp(static_cast<double>((random() >> 40) | (1u << 23)), -23);
    values.push_back(std::ldexp(kept + 0x1p-24, static_cast<int>(exponent(random)) / 2));
  }
  for (double v : values) {
    EXPECT_EQ(bits(RoundToVertexBits(v)), bits(reference(v))) << v;
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(std::isnan(RoundToVertexBits(nan)));
}

}  // namespace
}  // namespace rayspace::lightfield
