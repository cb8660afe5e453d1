#include "aquaev/eval/trajectory.hpp"

#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <istream>
#include <limits>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"

namespace aquaev::eval {
namespace {

/// A quaternion whose norm is below this cannot be normalised meaningfully (numerical guard).
constexpr double kMinQuaternionNorm = 1e-9;

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::vector<std::string_view> split_whitespace(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    if (i >= s.size()) break;
    std::size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t') ++j;
    out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

std::vector<std::string_view> split_commas(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (true) {
    const auto j = s.find(',', i);
    out.push_back(trim(s.substr(i, j == std::string_view::npos ? std::string_view::npos : j - i)));
    if (j == std::string_view::npos) break;
    i = j + 1;
  }
  return out;
}

/// A row's place in its file, formatted as `file:line` only when an error is reported.
struct Where {
  const std::string& name;
  std::size_t line;
  [[nodiscard]] std::string str() const { return fmt::format("{}:{}", name, line); }
};

/// Parses a finite double or throws InputError naming the location and the column.
double parse_value(std::string_view text, const Where& where, std::string_view column) {
  double v = 0.0;
  const char* b = text.data();
  const char* e = text.data() + text.size();
  if (!text.empty() && *b == '+') ++b;  // from_chars rejects a leading '+'
  const auto [ptr, ec] = std::from_chars(b, e, v);
  if (text.empty() || ec != std::errc() || ptr != e) {
    // from_chars also rejects "nan"/"inf" spellings only partially; report them as not finite.
    std::string lower(text);
    for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (lower.find("nan") != std::string::npos || lower.find("inf") != std::string::npos) {
      throw InputError(fmt::format("{}: {} is not finite ('{}')", where.str(), column, text));
    }
    throw InputError(fmt::format("{}: {} is not a number ('{}')", where.str(), column, text));
  }
  if (!std::isfinite(v)) {
    throw InputError(fmt::format("{}: {} is not finite ('{}')", where.str(), column, text));
  }
  return v;
}

TimeNs parse_stamp(std::string_view text, int decimals, const Where& where) {
  const auto t = parse_decimal_ns(text, decimals);
  if (!t) {
    throw InputError(
        fmt::format("{}: timestamp is not a number or out of range ('{}')", where.str(), text));
  }
  return *t;
}

Eigen::Quaterniond make_quaternion(double w, double x, double y, double z, const Where& where) {
  Eigen::Quaterniond q(w, x, y, z);
  const double n = q.norm();
  if (!std::isfinite(n) || n < kMinQuaternionNorm) {
    throw InputError(fmt::format("{}: quaternion cannot be normalised (norm {})", where.str(), n));
  }
  q.coeffs() /= n;
  return q;
}

std::string format_double(double v) {
  std::array<char, 64> buf{};
  const auto [ptr, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  (void)ec;
  return std::string(buf.data(), ptr);
}

std::ifstream open_for_reading(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw InputError(fmt::format("trajectory file '{}' is a directory", path));
  }
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("cannot open trajectory file '{}'", path));
  return in;
}

void require_nonempty(const Trajectory& t, const std::string& name) {
  if (t.empty()) throw InputError(fmt::format("{}: trajectory has no poses", name));
}

bool ends_with(const std::string& s, std::string_view suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i) {
    const char a = static_cast<char>(
        std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])));
    if (a != suffix[i]) return false;
  }
  return true;
}

}  // namespace

std::string_view format_name(TrajectoryFormat f) {
  return f == TrajectoryFormat::kTum ? "tum" : "euroc";
}

std::optional<TimeNs> parse_decimal_ns(std::string_view s, int decimals) {
  // sign, digits with one optional point, optional exponent.
  std::size_t i = 0;
  bool negative = false;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) negative = s[i++] == '-';
  std::string digits;  // all mantissa digits, leading zeros dropped
  int frac_digits = 0;
  bool seen_point = false, any_digit = false;
  for (; i < s.size(); ++i) {
    const char c = s[i];
    if (c >= '0' && c <= '9') {
      any_digit = true;
      if (!(digits.empty() && c == '0')) digits.push_back(c);
      if (seen_point) ++frac_digits;
    } else if (c == '.' && !seen_point) {
      seen_point = true;
    } else {
      break;
    }
  }
  if (!any_digit) return std::nullopt;
  long exponent = 0;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    bool eneg = false;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) eneg = s[i++] == '-';
    if (i >= s.size()) return std::nullopt;
    for (; i < s.size(); ++i) {
      if (s[i] < '0' || s[i] > '9') return std::nullopt;
      exponent = exponent * 10 + (s[i] - '0');
      if (exponent > 100000) return std::nullopt;
    }
    if (eneg) exponent = -exponent;
  }
  if (i != s.size()) return std::nullopt;
  // value = digits * 10^shift in ns (digits may carry dropped leading zeros: they do not matter).
  const long shift = static_cast<long>(decimals) + exponent - frac_digits;
  std::string int_part = digits;
  bool round_up = false;
  if (shift >= 0) {
    if (!int_part.empty())
      int_part.append(static_cast<std::size_t>(std::min<long>(shift, 40)), '0');
  } else {
    const long drop = -shift;
    if (drop >= static_cast<long>(int_part.size())) {
      // Only the first dropped digit matters for rounding (half away from zero).
      round_up =
          drop == static_cast<long>(int_part.size()) && !int_part.empty() && int_part[0] >= '5';
      int_part.clear();
    } else {
      const std::size_t keep = int_part.size() - static_cast<std::size_t>(drop);
      round_up = int_part[keep] >= '5';
      int_part.resize(keep);
    }
  }
  if (int_part.size() > 19) return std::nullopt;
  std::uint64_t mag = 0;
  for (char c : int_part) mag = mag * 10 + static_cast<std::uint64_t>(c - '0');
  if (int_part.size() == 19 && int_part > "9223372036854775807") return std::nullopt;
  if (round_up) ++mag;
  if (mag > static_cast<std::uint64_t>(std::numeric_limits<TimeNs>::max())) return std::nullopt;
  const auto v = static_cast<TimeNs>(mag);
  return negative ? -v : v;
}

std::string format_seconds(TimeNs t_ns) {
  const bool negative = t_ns < 0;
  // Magnitude without overflow at INT64_MIN.
  const std::uint64_t mag =
      negative ? static_cast<std::uint64_t>(-(t_ns + 1)) + 1U : static_cast<std::uint64_t>(t_ns);
  return fmt::format("{}{}.{:09d}", negative ? "-" : "", mag / 1'000'000'000ULL,
                     mag % 1'000'000'000ULL);
}

Trajectory parse_tum(std::istream& in, const std::string& name) {
  Trajectory out;
  std::string line;
  std::size_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const std::string_view body = trim(line);
    if (body.empty() || body.front() == '#') continue;
    const Where where{name, lineno};
    const auto f = split_whitespace(body);
    if (f.size() != 8) {
      throw InputError(fmt::format("{}: expected 8 columns 't tx ty tz qx qy qz qw', found {}",
                                   where.str(), f.size()));
    }
    static constexpr std::array<std::string_view, 8> kCols = {"t",  "tx", "ty", "tz",
                                                              "qx", "qy", "qz", "qw"};
    PoseStamped p;
    p.t_ns = parse_stamp(f[0], 9, where);
    std::array<double, 7> v{};
    for (std::size_t k = 0; k < 7; ++k) v[k] = parse_value(f[k + 1], where, kCols[k + 1]);
    p.p_w_b = Eigen::Vector3d(v[0], v[1], v[2]);
    p.q_w_b = make_quaternion(v[6], v[3], v[4], v[5], where);
    out.push_back(p);
  }
  if (in.bad()) throw InputError(fmt::format("{}: read error", name));
  return out;
}

Trajectory parse_euroc(std::istream& in, const std::string& name) {
  Trajectory out;
  std::string line;
  std::size_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const std::string_view body = trim(line);
    if (body.empty() || body.front() == '#') continue;
    const Where where{name, lineno};
    const auto f = split_commas(body);
    if (f.size() < 8) {
      throw InputError(fmt::format(
          "{}: expected at least 8 comma-separated columns 't_ns, px, py, pz, qw, qx, qy, qz', "
          "found {}",
          where.str(), f.size()));
    }
    static constexpr std::array<std::string_view, 8> kCols = {"timestamp", "p_x", "p_y", "p_z",
                                                              "q_w",       "q_x", "q_y", "q_z"};
    PoseStamped p;
    p.t_ns = parse_stamp(f[0], 0, where);
    std::array<double, 7> v{};
    for (std::size_t k = 0; k < 7; ++k) v[k] = parse_value(f[k + 1], where, kCols[k + 1]);
    p.p_w_b = Eigen::Vector3d(v[0], v[1], v[2]);
    p.q_w_b = make_quaternion(v[3], v[4], v[5], v[6], where);
    out.push_back(p);
  }
  if (in.bad()) throw InputError(fmt::format("{}: read error", name));
  return out;
}

TrajectoryFormat detect_format(const std::string& path) {
  if (ends_with(path, ".csv")) return TrajectoryFormat::kEuroc;
  if (ends_with(path, ".txt") || ends_with(path, ".tum")) return TrajectoryFormat::kTum;
  std::ifstream in = open_for_reading(path);
  std::string line;
  while (std::getline(in, line)) {
    const std::string_view body = trim(line);
    if (body.empty() || body.front() == '#') continue;
    return body.find(',') != std::string_view::npos ? TrajectoryFormat::kEuroc
                                                    : TrajectoryFormat::kTum;
  }
  return TrajectoryFormat::kTum;
}

Trajectory read_tum(const std::string& path) {
  std::ifstream in = open_for_reading(path);
  Trajectory t = parse_tum(in, path);
  require_nonempty(t, path);
  return t;
}

Trajectory read_euroc(const std::string& path) {
  std::ifstream in = open_for_reading(path);
  Trajectory t = parse_euroc(in, path);
  require_nonempty(t, path);
  return t;
}

Trajectory read_trajectory(const std::string& path, std::optional<TrajectoryFormat> format) {
  const TrajectoryFormat f = format ? *format : detect_format(path);
  return f == TrajectoryFormat::kTum ? read_tum(path) : read_euroc(path);
}

void write_tum(std::ostream& out, const Trajectory& traj) {
  for (const PoseStamped& p : traj) {
    const Eigen::Quaterniond& q = p.q_w_b;
    out << format_seconds(p.t_ns) << ' ' << format_double(p.p_w_b.x()) << ' '
        << format_double(p.p_w_b.y()) << ' ' << format_double(p.p_w_b.z()) << ' '
        << format_double(q.x()) << ' ' << format_double(q.y()) << ' ' << format_double(q.z()) << ' '
        << format_double(q.w()) << '\n';
  }
}

void write_euroc(std::ostream& out, const Trajectory& traj) {
  out << "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],"
         "q_RS_z []\n";
  for (const PoseStamped& p : traj) {
    const Eigen::Quaterniond& q = p.q_w_b;
    out << p.t_ns << ',' << format_double(p.p_w_b.x()) << ',' << format_double(p.p_w_b.y()) << ','
        << format_double(p.p_w_b.z()) << ',' << format_double(q.w()) << ',' << format_double(q.x())
        << ',' << format_double(q.y()) << ',' << format_double(q.z()) << '\n';
  }
}

void write_trajectory(const std::string& path, const Trajectory& traj, TrajectoryFormat format) {
  std::ofstream out(path);
  if (!out) throw InputError(fmt::format("cannot write trajectory file '{}'", path));
  if (format == TrajectoryFormat::kTum) {
    write_tum(out, traj);
  } else {
    write_euroc(out, traj);
  }
  out.close();
  if (!out) throw InputError(fmt::format("write failed for trajectory file '{}'", path));
}

double path_length(const Trajectory& t) {
  double len = 0.0;
  for (std::size_t i = 1; i < t.size(); ++i) len += (t[i].p_w_b - t[i - 1].p_w_b).norm();
  return len;
}

}  // namespace aquaev::eval
