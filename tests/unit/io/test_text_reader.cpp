/// The event-line fast path of src/io/text_reader.hpp against the general path (LineReader::next
/// + Fields, the reading the ECD reader had before the fast path): on random and edge-case lines,
/// line by line and through files, the results and the error messages must be the same.

#include <random>
#include <string>
#include <variant>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "../../../src/io/text_reader.hpp"
#include "io_test_util.hpp"

namespace aquaev::io {
namespace {

using detail::EventFields;
using detail::LineReader;

/// A result or an error message.
using Outcome = std::variant<EventFields, std::string>;

std::string show(const Outcome& o) {
  if (const auto* e = std::get_if<EventFields>(&o))
    return fmt::format("{} {} {} {}", e->t, e->x, e->y, e->p);
  return "error: " + std::get<std::string>(o);
}

/// Every data line of a file, the general way.
std::vector<Outcome> read_general(const std::string& path) {
  std::vector<Outcome> out;
  LineReader r(path);
  std::string_view line;
  try {
    while (r.next(line)) out.emplace_back(detail::parse_event_general(line, r));
  } catch (const InputError& e) {
    out.emplace_back(std::string(e.what()));
  }
  return out;
}

/// Every data line of a file through next_event (fast path from the block, else general).
std::vector<Outcome> read_fast(const std::string& path) {
  std::vector<Outcome> out;
  LineReader r(path);
  EventFields e;
  try {
    while (detail::next_event(r, e)) out.emplace_back(e);
  } catch (const InputError& err) {
    out.emplace_back(std::string(err.what()));
  }
  return out;
}

std::vector<std::string> edge_lines() {
  return {
      "0 0 0 0",
      "0.0 0 0 0",
      "1 2 3 4",
      "1. 2 3 4",
      ".5 1 2 3",
      "1.5 1 2 1",
      "1468939993.000000001 12 34 1",
      "1.123456789 1 2 3",
      "1.12345678 1 2 3",
      "1.1234567891 1 2 3",  // 10 fraction digits: truncated to 9
      "1.123456789123456789 1 2 3",
      "1.123456789x 1 2 3",  // after the 9th digit nothing is checked
      "1.12345678x 1 2 3",
      "00000001.5 00007 0008 0001",
      "9223372035.999999999 1 2 3",  // the largest time
      "9223372036 1 2 3",            // out of range
      "9223372035.9999999999 1 2 3",
      "99999999999 1 2 3",
      "99999999999999999999 1 2 3",
      "1e3 1 2 3",
      "1E3 1 2 3",
      "1.5e-3 1 2 3",
      "1.5E+2 1 2 3",
      "1.5e 1 2 3",
      "-1e3 1 2 3",
      "1e400 1 2 3",
      "+1.5 1 2 3",
      "-1.5 1 2 3",
      "-0 1 2 3",
      "-0.0 1 2 3",
      "1.5 +1 2 3",
      "1.5 -1 2 3",
      "1.5 1 -2 3",
      "1.5 1 2 -1",
      "1.5 1 2 +1",
      "1.5 1 2",
      "1.5",
      "1.5 1 2 3 4",
      "1.5 1 2 3 x",
      "1.5 1 2 3,",
      "1.5,1,2,3",
      "1.5, 1, 2, 3",
      "1.5\t1\t2\t1",
      "1.5 \t ,1  2\t\t3",
      "1.5 1 2 3\r",
      "1.5 1 2 3 \t ",
      "  1.5 1 2 3",
      "\t1.5 1 2 3",
      "1.5 65535 65535 1",
      "1.5 65536 0 1",
      "1.5 123456789 2 3",
      "1.5 1234567890 2 3",
      "1.5 99999999999999999999 2 3",
      "1.5 0x10 2 3",
      "1.5 1.0 2 3",
      "1.5 a 2 3",
      "1..5 1 2 3",
      "1.5.5 1 2 3",
      "1.5a 1 2 3",
      "1,5 1 2 3",
      "# t x y p",
      "#1.5 1 2 3",
      "",
      "   ",
      "t x y p",
      "timestamp,x,y,polarity",
      "12345678 1 2 3",
      "123456789 1 2 3",
      "1234567890.123456789 1 2 3",
      "12345678901 1 2 3",
  };
}

/// Random lines built from good and bad pieces.
std::vector<std::string> random_lines(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  const auto pick = [&](int k) { return static_cast<int>(rng() % static_cast<unsigned>(k)); };
  const auto digits = [&](int len) {
    std::string s;
    for (int i = 0; i < len; ++i) s.push_back(static_cast<char>('0' + pick(10)));
    return s;
  };
  const auto integer = [&]() {
    switch (pick(40)) {
      case 0:
        return "-" + digits(1 + pick(3));
      case 1:
        return "+" + digits(1 + pick(3));
      case 2:
        return digits(9 + pick(12));
      case 3:
        return std::string();
      case 4:
        return digits(1 + pick(3)) + "x";
      case 5:
        return std::string("65536");
      default:
        return digits(1 + pick(5));
    }
  };
  const char* seps[] = {" ", " ", " ", "\t", ",", "  ", " ,", ", ", "\t "};
  std::vector<std::string> lines;
  for (std::size_t i = 0; i < n; ++i) {
    std::string t;
    if (pick(20) == 0) t += pick(2) == 0 ? "+" : "-";
    t += digits(pick(20) == 0 ? 0 : pick(5) == 0 ? 9 + pick(4) : 1 + pick(4));
    if (pick(10) != 0) {
      t += ".";
      t += digits(pick(8) == 0 ? pick(15) : 9);
    }
    if (pick(20) == 0) {
      t += pick(2) == 0 ? "e" : "E";
      if (pick(2) == 0) t += pick(2) == 0 ? "-" : "+";
      t += digits(pick(3));
    }
    if (pick(40) == 0)
      t.insert(static_cast<std::size_t>(pick(static_cast<int>(t.size()) + 1)), 1, "x.:/ "[pick(5)]);
    std::string line = pick(20) == 0 ? std::string(" \t").substr(0, 1 + pick(2)) : "";
    line += t;
    const int cols = pick(20) == 0 ? pick(6) : 3;
    for (int c = 0; c < cols; ++c) line += seps[pick(9)] + integer();
    if (pick(10) == 0) line += seps[pick(9)];
    if (pick(30) == 0) line = "# " + line;
    lines.push_back(line);
  }
  return lines;
}

/// A line as LineReader::next gives it.
std::string_view trimmed(std::string_view line) {
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t'))
    line.remove_suffix(1);
  while (!line.empty() && (line.front() == ' ' || line.front() == '\t')) line.remove_prefix(1);
  return line;
}

/// The fast path on one trimmed line: when it takes the line its result is the general one.
void expect_line_agrees(const std::string& raw, const LineReader& r) {
  const std::string_view line = trimmed(raw);
  if (line.empty() || line.front() == '#') return;
  // in a string of its own (scalar loads) and followed by more bytes (eight-byte loads)
  const std::string padded = std::string(line) + "\n9 9 9 9\n";
  for (const std::string_view s : {line, std::string_view(padded).substr(0, line.size())}) {
    EventFields fast;
    if (!detail::parse_event_fast(s, fast)) continue;
    EventFields general;
    ASSERT_NO_THROW(general = detail::parse_event_general(s, r)) << "'" << raw << "'";
    EXPECT_EQ(show(fast), show(general)) << "'" << raw << "'";
  }
}

TEST(TextReader, EventFastPathAgreesWithGeneralPathLineByLine) {
  test::TempDir dir;
  const std::string any = dir.file("any.txt");
  std::ofstream(any) << "0 0 0 0\n";
  const LineReader r(any);
  std::size_t taken = 0;
  std::vector<std::string> lines = edge_lines();
  const auto more = random_lines(200'000, 7);
  lines.insert(lines.end(), more.begin(), more.end());
  for (const std::string& l : lines) {
    expect_line_agrees(l, r);
    EventFields e;
    taken += detail::parse_event_fast(l, e) ? 1 : 0;
  }
  // both paths are exercised
  EXPECT_GT(taken, lines.size() / 4);
  EXPECT_LT(taken, lines.size() * 9 / 10);
}

TEST(TextReader, EventFastPathAgreesWithGeneralPathThroughFiles) {
  test::TempDir dir;
  const std::string f = dir.file("events.txt");
  std::ofstream(dir.file("any.txt")) << "0 0 0 0\n";
  const LineReader any(dir.file("any.txt"));
  // whether the general path reads a line without an error (comments and blank lines: yes)
  const auto good = [&](const std::string& l) {
    const std::string_view t = trimmed(l);
    if (t.empty() || t.front() == '#') return true;
    try {
      (void)detail::parse_event_general(t, any);
      return true;
    } catch (const InputError&) {
      return false;
    }
  };
  std::vector<std::string> lines = edge_lines();
  const auto more = random_lines(20'000, 11);
  lines.insert(lines.end(), more.begin(), more.end());
  const char* endings[] = {"\n", "\r\n", "\r\r\n", " \n", "\t\r\n"};
  const auto same = [&](const std::string& what) {
    const auto a = read_fast(f), b = read_general(f);
    ASSERT_EQ(a.size(), b.size()) << what;
    for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(show(a[i]), show(b[i])) << what;
  };
  // the lines the general path reads without an error: all in one file, with mixed endings
  std::size_t k = 0, errors = 0;
  {
    std::ofstream o(f, std::ios::binary | std::ios::trunc);
    for (const std::string& l : lines) {
      if (!good(l)) continue;
      o << l << endings[k++ % 5];
    }
  }
  same("all good lines");
  // a line with an error: between good ones (its line number counts), with some line ending,
  // and once as the last line without '\n' (the edge cases and the first 300 random ones)
  for (const std::string& l : lines) {
    if (good(l)) continue;
    if (++errors > 370) break;
    for (const bool last : {false, true}) {
      {
        std::ofstream o(f, std::ios::binary | std::ios::trunc);
        o << "# t x y p\n1.000000001 1 2 1\n\n2.5 3 4 0\r\n" << l;
        if (!last) o << endings[k % 5] << "3.000000000 5 6 1" << endings[k % 5];
        ++k;
      }
      same("'" + l + "'");
    }
  }
  EXPECT_GT(errors, 300u);
}

/// Many lines across several 1 MB blocks (lines cut by block ends), every ending.
TEST(TextReader, EventFastPathAcrossBlocks) {
  test::TempDir dir;
  const std::string f = dir.file("events.txt");
  std::mt19937 rng(3);
  {
    std::ofstream o(f, std::ios::binary);
    const char* endings[] = {"\n", "\r\n", " \n"};
    for (int i = 0; i < 150'000; ++i) {
      o << fmt::format("{}.{:0{}d} {} {} {}{}", 1'400'000'000 + i / 1000, rng() % 1'000'000'000, 9,
                       rng() % 1'000'000, rng() % 500, rng() % 2, endings[rng() % 3]);
      if (i % 1000 == 0) o << "# comment\n\n";
      if (i % 777 == 0) o << fmt::format("{}.5e-1 {} {} {}\n", i, rng() % 500, rng() % 500, 1);
    }
  }
  const auto a = read_fast(f), b = read_general(f);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 150'000u);
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(show(a[i]), show(b[i])) << i;
}

}  // namespace
}  // namespace aquaev::io
