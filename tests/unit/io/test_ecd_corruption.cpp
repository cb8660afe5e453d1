/// Event Camera Dataset folders (text): 100 seeded truncations, byte flips and absurd values /
/// lengths of events.txt each give a clear InputError (naming file:line) or a read whose events
/// are at most those written; never a crash or a hang.

#include <algorithm>
#include <fstream>
#include <random>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "corruption.hpp"
#include "io_test_util.hpp"

namespace aquaev::io {
namespace {

class EcdCorruption : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string ev = "# t x y p\n";
    for (int i = 0; i < 3000; ++i)
      ev += fmt::format("1468939993.{:09d} {} {} {}\n", 1 + 100003LL * i, i % 240, i % 180, i % 2);
    events_.assign(ev.begin(), ev.end());
    std::ofstream imu(dir_.path() / "imu.txt");
    for (int i = 0; i < 300; ++i)
      imu << fmt::format("1468939993.{:09d} 0.1 0.2 9.8 0.01 0.02 0.03\n", i * 1'000'000);
  }
  test::Outcome read(const std::vector<char>& events) {
    test::spill((dir_.path() / "events.txt").string(), events, events.size());
    return test::drain(dir_.path().string());
  }
  void expect_clear_error(const test::Outcome& o, int trial) {
    if (!o.error) return;
    EXPECT_NE(o.what.find("events.txt"), std::string::npos) << "trial " << trial << ": " << o.what;
  }
  test::TempDir dir_;
  std::vector<char> events_;
  static constexpr std::uint64_t kEvents = 3000;
};

TEST_F(EcdCorruption, HundredTruncationsGiveAnErrorOrFewerEvents) {
  std::mt19937 rng(707);
  int errors = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const test::Outcome o = read(test::truncated(events_, rng));
    expect_clear_error(o, trial);
    errors += o.error ? 1 : 0;
    EXPECT_LE(o.events, kEvents) << trial;
  }
  std::printf("ECD truncations: %d errors (a cut last line), %d shorter reads\n", errors,
              100 - errors);
}

TEST_F(EcdCorruption, HundredByteFlipsGiveAnErrorOrAtMostTheLines) {
  std::mt19937 rng(808);
  int errors = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const test::Outcome o = read(test::flipped(events_, rng));
    expect_clear_error(o, trial);
    errors += o.error ? 1 : 0;
    EXPECT_LE(o.events, kEvents + 8) << trial;  // a flipped byte may split a line in two
  }
  std::printf("ECD byte flips: %d errors, %d reads\n", errors, 100 - errors);
}

TEST_F(EcdCorruption, HundredAbsurdValuesAndLengthsAreErrorsOrCounted) {
  // A line with a time beyond int64 ns, a negative or signed-fraction time, coordinates beyond
  // 16 bits, a time of 10^300 s or more, or a line of more than 1 MiB (longer than a read
  // block; extra columns are ignored, its time is late for the lines after it).
  std::mt19937 rng(909);
  int errors = 0, counted = 0;
  for (int trial = 0; trial < 100; ++trial) {
    std::string bad;
    switch (trial % 6) {
      case 0:
        bad = fmt::format("{}9468939993.5 1 2 1", rng());
        break;
      case 1:
        bad = fmt::format("-{}.5 1 2 1", rng() % 1000);
        break;
      case 2:
        bad = fmt::format("1468939993.-{} 1 2 1", rng() % 1000);
        break;
      case 3:
        bad = fmt::format("1468939994.0 {} {} 1", 65536 + rng() % 100000, rng() % 100);
        break;
      case 4:
        bad = fmt::format("1e{} 1 2 1", 300 + rng() % 200);
        break;
      default:
        bad = "1468939994.0 1 2 1" + std::string((1 << 20) + rng() % 5000, ' ') + "x";
    }
    std::vector<char> b = events_;
    const std::string line = bad + "\n";
    const auto at = std::find(b.begin() + static_cast<std::ptrdiff_t>(b.size() / 2), b.end(), '\n');
    b.insert(at + 1, line.begin(), line.end());  // a line of its own in the middle
    const test::Outcome o = read(b);
    expect_clear_error(o, trial);
    errors += o.error ? 1 : 0;
    counted += (!o.error && o.stats.dropped_out_of_bounds > 0) ? 1 : 0;
    EXPECT_LE(o.events, kEvents + 1) << trial;
    if (trial % 6 == 3) {  // coordinates beyond 16 bits: dropped and counted
      EXPECT_FALSE(o.error) << o.what;
      EXPECT_EQ(o.stats.dropped_out_of_bounds, 1u) << trial;
    } else if (trial % 6 != 5) {  // impossible times: an error naming the line
      EXPECT_TRUE(o.error) << "trial " << trial << " line '" << bad.substr(0, 40) << "'";
    }
  }
  std::printf("ECD absurd values: %d errors, %d reads with counted out-of-bounds events\n", errors,
              counted);
}

}  // namespace
}  // namespace aquaev::io
