/// HDF5 inputs (DSEC with Blosc, TUM-VIE, MVSEC stereo) made by tests/scripts/make_h5.py (h5py).

#include <cstdio>
#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "aquaev/io/event_source.hpp"
#include "aquaev/io/inspect.hpp"

#include "io_test_util.hpp"

namespace aquaev::io {
namespace {

constexpr int kN = 300'000;  // more than one read block (2^18)

/// Runs make_h5.py; returns its exit code (3 = h5py or Blosc unavailable).
int make(const std::string& layout, const std::string& out, bool blosc, std::string* msg) {
  const std::string cmd =
      fmt::format("/usr/bin/python3 {}/tests/scripts/make_h5.py {} {} {} {} 2>&1",
                  AQUAEV_SOURCE_DIR, layout, out, kN, blosc ? "blosc" : "");
  std::FILE* f = ::popen(cmd.c_str(), "r");
  if (f == nullptr) return -1;
  char buf[512];
  while (std::fgets(buf, sizeof buf, f) != nullptr) *msg += buf;
  const int st = ::pclose(f);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

#define MAKE_OR_SKIP(layout, file, blosc)                                         \
  if (!AQUAEV_HAVE_HDF5) GTEST_SKIP() << "built without HDF5 support";            \
  if (!std::filesystem::exists("/usr/bin/python3")) GTEST_SKIP() << "no python3"; \
  {                                                                               \
    std::string msg;                                                              \
    const int rc = make(layout, file, blosc, &msg);                               \
    if (rc == 3) GTEST_SKIP() << msg;                                             \
    ASSERT_EQ(rc, 0) << msg;                                                      \
  }

Event expected(int i, TimeNs t0_ns, std::uint16_t dx = 0) {
  return Event{t0_ns + (1000 + 37LL * i) * 1000, static_cast<std::uint16_t>(i % 640 + dx),
               static_cast<std::uint16_t>((7 * i) % 480), i % 3 == 0};
}

EventArray read_left(const std::string& path, EventArray* right = nullptr) {
  SourceOptions o;
  auto src = open_event_source(path, o);
  EXPECT_EQ(src->info().format, "hdf5");
  EventArray all;
  while (auto p = src->next()) {
    all.insert(all.end(), p->left.begin(), p->left.end());
    if (right != nullptr) right->insert(right->end(), p->right.begin(), p->right.end());
  }
  return all;
}

TEST(Hdf5Source, DsecWithBlosc) {
  test::TempDir dir;
  const std::string f = dir.file("dsec.h5");
  MAKE_OR_SKIP("dsec", f, true);
  const EventArray ev = read_left(f);
  ASSERT_EQ(ev.size(), static_cast<std::size_t>(kN));
  const TimeNs t0 = 1'600'000'000'000'000LL * 1000;  // t_offset [us] -> ns
  for (int i : {0, 1, 262'143, 262'144, kN - 1})
    EXPECT_EQ(ev[static_cast<std::size_t>(i)], expected(i, t0)) << i;
  const InputSummary s = inspect_input(f);
  ASSERT_EQ(s.topics.size(), 1u);
  EXPECT_EQ(s.topics[0].type, "dsec/events");
  EXPECT_EQ(s.topics[0].events, static_cast<std::uint64_t>(kN));
  EXPECT_EQ(s.topics[0].on, static_cast<std::uint64_t>((kN + 2) / 3));
}

TEST(Hdf5Source, TumVie) {
  test::TempDir dir;
  const std::string f = dir.file("tumvie.h5");
  MAKE_OR_SKIP("tumvie", f, false);
  const EventArray ev = read_left(f);
  ASSERT_EQ(ev.size(), static_cast<std::size_t>(kN));
  EXPECT_EQ(ev.back(), expected(kN - 1, 0));
}

TEST(Hdf5Source, DsecStereoFromTwoFiles) {
  test::TempDir dir;
  MAKE_OR_SKIP("tumvie", dir.file("left.h5"), false);
  MAKE_OR_SKIP("tumvie", dir.file("right.h5"), false);
  SourceOptions o;
  o.right_topic = "right.h5";  // relative to the left file's folder
  auto src = open_event_source(dir.file("left.h5"), o);
  EXPECT_TRUE(src->info().has_right);
  std::size_t l = 0, r = 0;
  while (auto p = src->next()) {
    l += p->left.size();
    r += p->right.size();
  }
  EXPECT_EQ(l, static_cast<std::size_t>(kN));
  EXPECT_EQ(r, static_cast<std::size_t>(kN));
}

TEST(Hdf5Source, MvsecStereo) {
  test::TempDir dir;
  const std::string f = dir.file("mvsec.h5");
  MAKE_OR_SKIP("mvsec", f, false);
  EventArray right;
  const EventArray left = read_left(f, &right);
  ASSERT_EQ(left.size(), static_cast<std::size_t>(kN));
  ASSERT_EQ(right.size(), static_cast<std::size_t>(kN));
  // MVSEC stores epoch seconds as float64: ~0.24 us resolution, so compare within 1 us.
  const Event e = expected(kN - 1, 0, 5);
  EXPECT_EQ(right.back().x, e.x);
  EXPECT_EQ(right.back().polarity, e.polarity);
  EXPECT_NEAR(static_cast<double>(right.back().t_ns - 1'500'000'000'000'000'000),
              static_cast<double>(e.t_ns), 1000.0);
}

TEST(Hdf5Source, NotAnEventFileIsAnError) {
  test::TempDir dir;
  const std::string f = dir.file("other.h5");
  if (!AQUAEV_HAVE_HDF5) GTEST_SKIP() << "built without HDF5 support";
  std::string msg;
  const std::string cmd = fmt::format(
      "/usr/bin/python3 -c \"import h5py; h5py.File('{}', 'w').create_dataset('foo', data=[1])\" "
      "2>&1",
      f);
  if (std::system(cmd.c_str()) != 0) GTEST_SKIP() << "h5py unavailable";
  EXPECT_THROW(open_event_source(f, SourceOptions{}), InputError);
}

}  // namespace
}  // namespace aquaev::io
