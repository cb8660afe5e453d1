#pragma once
/// \file Internal: text files read line by line in blocks (memory does not grow with the file),
/// and whitespace- or comma-separated fields with exact nanosecond times. Shared by the Event
/// Camera Dataset reader (events.txt, imu.txt, groundtruth.txt) and the IMU CSV reader.

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstdio>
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
    constexpr std::int64_t kMaxSeconds =
        (std::numeric_limits<std::int64_t>::max() - (kNsPerSecond - 1)) / kNsPerSecond;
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
      if (!(d >= 0.0) || d > static_cast<double>(kMaxSeconds)) out_of_range(t);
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
    if (sec > kMaxSeconds) out_of_range(t);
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

}  // namespace aquaev::io::detail
