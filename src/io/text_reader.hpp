#pragma once
/// \file Internal: text files read line by line in blocks (memory does not grow with the file),
/// and whitespace- or comma-separated fields with exact nanosecond times. Shared by the Event
/// Camera Dataset reader (events.txt, imu.txt, groundtruth.txt) and the IMU CSV reader.

#include <algorithm>
#include <bit>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"
#include "aquaev/core/types.hpp"

namespace aquaev::io::detail {

constexpr std::size_t kTextBlockBytes = 1 << 20;  // read size (smaller files: their size)
/// The largest whole seconds a text time may have (int64 nanoseconds, ~292 years).
constexpr std::int64_t kMaxTextSeconds =
    (std::numeric_limits<std::int64_t>::max() - (kNsPerSecond - 1)) / kNsPerSecond;

/// Splits a file into lines, block by block; skips blank and '#' lines.
class LineReader {
 public:
  /// Reads from byte `from` on (> 0: the partial first line is skipped; for reading the tail).
  explicit LineReader(const std::filesystem::path& path, long from = 0)
      : path_(path.string()), tail_(from > 0) {
    f_ = std::fopen(path_.c_str(), "rb");
    if (f_ == nullptr) throw InputError(fmt::format("{}: cannot open", path_));
    std::error_code ec;
    const auto size = std::filesystem::file_size(path, ec);
    if (!ec)
      block_ = std::clamp<std::size_t>(static_cast<std::size_t>(size) + 1, 4096, kTextBlockBytes);
    if (tail_) {
      std::fseek(f_, from - 1, SEEK_SET);
      std::string_view skipped;
      raw_line(skipped);  // the rest of the line that byte from-1 belongs to
    }
  }
  ~LineReader() {
    if (f_ != nullptr) std::fclose(f_);
  }
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;

  /// The next data line, or false at the end of the file.
  bool next(std::string_view& line) {
    for (;;) {
      if (!raw_line(line)) return false;
      ++line_no_;
      while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) {
        line.remove_suffix(1);
      }
      std::size_t s = 0;
      while (s < line.size() && (line[s] == ' ' || line[s] == '\t')) ++s;
      line.remove_prefix(s);
      if (line.empty() || line.front() == '#') continue;
      return true;
    }
  }
  /// A line parsed straight from the block, without splitting and trimming it first: calls
  /// parse(begin, end) on the unread bytes; parse returns where the fields it took end, or
  /// nullptr. When the line ends there ('\n' or "\r\n") it is consumed and true returned; else
  /// nothing is consumed (read that line with next()).
  template <class Parse>
  bool take_line(Parse&& parse) {
    const char* const end = buf_.data() + buf_.size();
    const char* q = parse(buf_.data() + pos_, end);
    if (q == nullptr || q == end) return false;
    if (*q == '\r' && ++q == end) return false;
    if (*q != '\n') return false;
    pos_ = static_cast<std::size_t>(q + 1 - buf_.data());
    ++line_no_;
    return true;
  }
  [[nodiscard]] std::string where() const {
    return tail_ ? fmt::format("{}: near the end", path_) : fmt::format("{}:{}", path_, line_no_);
  }
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  /// The next line as it is in the file (without '\n'); false at the end.
  bool raw_line(std::string_view& line) {
    for (;;) {
      const std::size_t nl = buf_.find('\n', pos_);
      if (nl != std::string::npos) {
        line = std::string_view(buf_).substr(pos_, nl - pos_);
        pos_ = nl + 1;
        return true;
      }
      if (!fill()) {
        if (pos_ >= buf_.size()) return false;
        line = std::string_view(buf_).substr(pos_);  // last line without '\n'
        pos_ = buf_.size();
        return true;
      }
    }
  }
  bool fill() {
    if (eof_) return false;
    buf_.erase(0, pos_);
    pos_ = 0;
    const std::size_t old = buf_.size();
    buf_.resize(old + block_);
    const std::size_t n = std::fread(buf_.data() + old, 1, block_, f_);
    buf_.resize(old + n);
    if (n == 0) eof_ = true;
    return n > 0;
  }
  std::string path_;
  std::FILE* f_ = nullptr;
  std::string buf_;
  std::size_t pos_ = 0;
  std::size_t block_ = kTextBlockBytes;
  std::size_t line_no_ = 0;
  bool eof_ = false;
  bool tail_ = false;
};

/// Whitespace-separated fields of one line.
class Fields {
 public:
  Fields(std::string_view line, const LineReader& r) : s_(line), r_(r) {}
  std::string_view token() {
    while (p_ < s_.size() && (s_[p_] == ' ' || s_[p_] == '\t' || s_[p_] == ',')) ++p_;
    const std::size_t b = p_;
    while (p_ < s_.size() && s_[p_] != ' ' && s_[p_] != '\t' && s_[p_] != ',') ++p_;
    if (b == p_) throw InputError(fmt::format("{}: too few columns", r_.where()));
    return s_.substr(b, p_ - b);
  }
  /// Seconds as text -> exact nanoseconds (no double rounding at epoch scale). A time that is
  /// negative or beyond int64 nanoseconds (~292 years) is an InputError.
  TimeNs time() {
    const std::string_view t = token();
    // One pass for the exponent and the first '.' (string_view::find_first_of calls memchr
    // once per character: a third of the ECD reader's time).
    bool exponent = false;
    std::size_t dot = std::string_view::npos;
    for (std::size_t i = 0; i < t.size(); ++i) {
      const char c = t[i];
      if (c == 'e' || c == 'E') exponent = true;
      if (c == '.' && dot == std::string_view::npos) dot = i;
    }
    if (exponent) {
      double d = 0;
      parse(t, d);
      if (!(d >= 0.0) || d > static_cast<double>(kMaxTextSeconds)) out_of_range(t);
      return from_seconds(d);
    }
    const std::string_view whole = t.substr(0, dot);
    std::int64_t sec = 0;
    if (!whole.empty()) parse_int(whole, sec);
    std::int64_t frac = 0;
    if (dot != std::string_view::npos) {
      std::string_view f = t.substr(dot + 1);
      if (f.size() > 9) f = f.substr(0, 9);
      for (const char c : f) {
        if (c < '0' || c > '9') bad(t);
      }
      if (!f.empty()) parse_int(f, frac);
      for (std::size_t i = f.size(); i < 9; ++i) frac *= 10;
    }
    if (sec < 0 || (!whole.empty() && whole.front() == '-')) {
      throw InputError(fmt::format("{}: negative time '{}'", r_.where(), t));
    }
    if (sec > kMaxTextSeconds) out_of_range(t);
    return sec * kNsPerSecond + frac;
  }
  double number() {
    double d = 0;
    parse(token(), d);
    return d;
  }
  std::int64_t integer() {
    std::int64_t v = 0;
    parse_int(token(), v);
    return v;
  }

 private:
  void parse(std::string_view t, double& d) const {
    const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), d);
    if (ec != std::errc() || p != t.data() + t.size()) bad(t);
  }
  void parse_int(std::string_view t, std::int64_t& v) const {
    const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || p != t.data() + t.size()) bad(t);
  }
  [[noreturn]] void out_of_range(std::string_view t) const {
    throw InputError(fmt::format("{}: time '{}' is negative or out of range", r_.where(), t));
  }
  [[noreturn]] void bad(std::string_view t) const {
    throw InputError(fmt::format("{}: not a number: '{}'", r_.where(), t));
  }
  std::string_view s_;
  std::size_t p_ = 0;
  const LineReader& r_;
};

/// The fields of one event line `t x y p` as written (x, y, p not yet range-checked).
struct EventFields {
  TimeNs t = 0;
  std::int64_t x = 0, y = 0, p = 0;
  bool operator==(const EventFields&) const = default;
};

/// An event line through Fields: the general path (any number syntax Fields takes; errors).
inline EventFields parse_event_general(std::string_view line, const LineReader& r) {
  Fields f(line, r);
  EventFields e;
  e.t = f.time();
  e.x = f.integer();
  e.y = f.integer();
  e.p = f.integer();
  return e;
}

namespace fast {

inline bool digit(char c) { return static_cast<unsigned>(c - '0') < 10u; }
inline bool sep(char c) { return c == ' ' || c == '\t' || c == ','; }

/// Eight digit values (0-9, one a byte, the first the most significant) as a number.
inline std::int64_t eight_digit_value(std::uint64_t w) {
  w = (w * 10) + (w >> 8);  // pairs of digits in every other byte
  w = (((w & 0x000000FF000000FFULL) * (100 + (1000000ULL << 32))) +
       (((w >> 16) & 0x000000FF000000FFULL) * (1 + (10000ULL << 32)))) >>
      32;
  return static_cast<std::int64_t>(w);
}

/// 1..max digits at p into v (p advanced past them); false for none or more than max. Eight
/// bytes at a time when eight are left (little-endian loads; no branch per digit).
inline bool digits(const char*& p, const char* end, int max, std::int64_t& v) {
  const char* const b = p;
  std::int64_t a = 0;
  if (std::endian::native == std::endian::little && end - p >= 8) {
    std::uint64_t w = 0;
    std::memcpy(&w, p, 8);
    const std::uint64_t x = w ^ 0x3030303030303030ULL;  // digits -> 0..9, others >= 10
    // high bit of every byte >= 10 (the mask keeps the addition from carrying across bytes)
    const std::uint64_t other =
        (((x & 0x7F7F7F7F7F7F7F7FULL) + 0x7676767676767676ULL) | x) & 0x8080808080808080ULL;
    const int n = other == 0 ? 8 : std::countr_zero(other) >> 3;
    if (n == 0) return false;
    a = eight_digit_value(n == 8 ? x : x << (64 - 8 * n));  // leading zeros for n < 8
    p += n;
    if (n < 8) {
      v = a;
      return n <= max;
    }
  }
  while (p < end && digit(*p)) {
    if (p - b == max) return false;
    a = a * 10 + (*p++ - '0');
  }
  v = a;
  return p != b;
}

/// A separator run then 1-9 digits.
inline bool column(const char*& p, const char* end, std::int64_t& v) {
  if (p == end || !sep(*p)) return false;
  do ++p;
  while (p < end && sep(*p));
  return digits(p, end, 9, v);
}

}  // namespace fast

/// The fast path for the common event line: `SECONDS[.FRACTION] X Y P` with 1-10 digits of
/// seconds (at most kMaxTextSeconds), 1-9 fraction digits, x, y, p of 1-9 digits, separated by
/// spaces, tabs or commas. Parses from p on and returns where p's digits end (the caller checks
/// that the line ends there), or nullptr for anything else (a sign, an exponent, 10+ fraction
/// digits, an empty part, a malformed field); parse_event_general then gives the same result
/// or the error (tests/unit/io/test_text_reader.cpp compares them).
inline const char* parse_event_fields(const char* p, const char* end, EventFields& e) {
  std::int64_t sec = 0, frac = 0;
  if (!fast::digits(p, end, 10, sec) || sec > kMaxTextSeconds) return nullptr;
  if (p < end && *p == '.') {
    ++p;
    const char* const f = p;
    if (!fast::digits(p, end, 9, frac)) return nullptr;
    static constexpr std::int64_t kScale[10] = {
        1'000'000'000, 100'000'000, 10'000'000, 1'000'000, 100'000, 10'000, 1'000, 100, 10, 1};
    frac *= kScale[p - f];
  }
  std::int64_t x = 0, y = 0, pol = 0;
  if (!fast::column(p, end, x) || !fast::column(p, end, y) || !fast::column(p, end, pol))
    return nullptr;
  e.t = sec * kNsPerSecond + frac;
  e.x = x;
  e.y = y;
  e.p = pol;
  return p;
}

/// The fast path on a line as LineReader::next gives it (trimmed): true when it took the whole
/// line, with the result parse_event_general would give.
inline bool parse_event_fast(std::string_view line, EventFields& e) {
  const char* const end = line.data() + line.size();
  return parse_event_fields(line.data(), end, e) == end;
}

/// The next event line of r (false at the end of the file): the fast path straight from the
/// block, else next() and the fast or the general path on the trimmed line.
inline bool next_event(LineReader& r, EventFields& e) {
  if (r.take_line([&e](const char* b, const char* end) { return parse_event_fields(b, end, e); }))
    return true;
  std::string_view line;
  if (!r.next(line)) return false;
  if (!parse_event_fast(line, e)) e = parse_event_general(line, r);
  return true;
}

}  // namespace aquaev::io::detail
