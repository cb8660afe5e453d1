#pragma once
/// \file How option structs describe themselves to configuration readers and printers.
///
/// Every module keeps its options in a plain struct with defaults in the struct and a member
///
///   template <class V> void visit(V& v) {
///     v("max_features", max_features, params::positive());
///     v("eps_fb_px", eps_fb_px, params::positive());
///     params::choice(v, "mode", mode, {{"prior", Mode::kPrior}, {"none", Mode::kNone}});
///     v.section("klt", klt);   // a nested option struct
///   }
///
/// A visitor V provides operator() for bool, int, std::int64_t, double, std::string,
/// std::vector<double> and std::vector<std::string>, choice(key, name, allowed) and a template
/// section(key, sub). The YAML reader (io/yaml_params.hpp) and the printer below are visitors, so a
/// field is named once and read, validated and printed the same way everywhere.

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <ostream>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "aquaev/core/error.hpp"

namespace aquaev::params {

/// Allowed interval of a numeric option; describe() is used in error messages.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  [[nodiscard]] bool contains(double v) const {
    if (std::isnan(v)) return false;
    const bool above = lo_open ? v > lo : v >= lo;
    const bool below = hi_open ? v < hi : v <= hi;
    return above && below;
  }
  [[nodiscard]] bool unbounded() const { return std::isinf(lo) && std::isinf(hi); }
  /// "positive", "non-negative", "in [0, 1]", ">= 2", ... (empty when unbounded).
  [[nodiscard]] std::string describe() const {
    std::ostringstream s;
    if (unbounded()) return {};
    if (lo == 0.0 && std::isinf(hi)) return lo_open ? "positive" : "non-negative";
    if (std::isinf(hi)) {
      s << (lo_open ? "> " : ">= ") << lo;
    } else if (std::isinf(lo)) {
      s << (hi_open ? "< " : "<= ") << hi;
    } else {
      s << "in " << (lo_open ? '(' : '[') << lo << ", " << hi << (hi_open ? ')' : ']');
    }
    return s.str();
  }
};

inline Range any() { return {}; }
inline Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
inline Range non_negative() { return {0.0, std::numeric_limits<double>::infinity(), false, false}; }
inline Range at_least(double lo) {
  return {lo, std::numeric_limits<double>::infinity(), false, false};
}
inline Range greater_than(double lo) {
  return {lo, std::numeric_limits<double>::infinity(), true, false};
}
/// Closed interval [lo, hi].
inline Range in(double lo, double hi) { return {lo, hi, false, false}; }
/// Open interval (lo, hi).
inline Range open(double lo, double hi) { return {lo, hi, true, true}; }
/// Half-open interval (lo, hi].
inline Range open_closed(double lo, double hi) { return {lo, hi, true, false}; }

/// Binds an enum option to names; the visitor sees the name and the list of allowed names.
template <class V, class E>
void choice(V& v, std::string_view key, E& value,
            std::initializer_list<std::pair<std::string_view, E>> options) {
  std::string name;
  std::vector<std::string> allowed;
  for (const auto& [n, e] : options) {
    allowed.emplace_back(n);
    if (e == value) name = std::string(n);
  }
  v.choice(key, name, allowed);
  for (const auto& [n, e] : options) {
    if (n == name) value = e;
  }
}

/// Prints option structs as YAML that the reader accepts back unchanged.
class YamlPrinter {
 public:
  explicit YamlPrinter(std::ostream& out) : out_(out) {}

  void operator()(std::string_view key, bool& v) { line(key) << (v ? "true" : "false") << '\n'; }
  void operator()(std::string_view key, int& v, const Range& = {}) { line(key) << v << '\n'; }
  void operator()(std::string_view key, std::int64_t& v, const Range& = {}) {
    line(key) << v << '\n';
  }
  void operator()(std::string_view key, double& v, const Range& = {}) {
    line(key) << number(v) << '\n';
  }
  void operator()(std::string_view key, std::string& v) { line(key) << quote(v) << '\n'; }
  void operator()(std::string_view key, std::vector<double>& v, const Range& = {}) {
    auto& o = line(key);
    o << '[';
    for (std::size_t i = 0; i < v.size(); ++i) o << (i ? ", " : "") << number(v[i]);
    o << "]\n";
  }
  void operator()(std::string_view key, std::vector<std::string>& v) {
    auto& o = line(key);
    o << '[';
    for (std::size_t i = 0; i < v.size(); ++i) o << (i ? ", " : "") << quote(v[i]);
    o << "]\n";
  }
  void choice(std::string_view key, std::string& name, const std::vector<std::string>&) {
    line(key) << name << '\n';
  }
  template <class S>
  void section(std::string_view key, S& sub) {
    out_ << std::string(2 * depth_, ' ') << key << ":\n";
    ++depth_;
    sub.visit(*this);
    --depth_;
  }

 private:
  std::ostream& line(std::string_view key) {
    return out_ << std::string(2 * depth_, ' ') << key << ": ";
  }
  static std::string number(double v) {
    std::ostringstream s;
    s.precision(10);
    s << v;
    std::string r = s.str();
    if (r.find_first_of(".eEn") == std::string::npos) r += ".0";  // keep it a float in YAML
    return r;
  }
  static std::string quote(const std::string& v) {
    std::string r = "\"";
    for (char c : v) {
      if (c == '"' || c == '\\') r += '\\';
      r += c;
    }
    return r + "\"";
  }
  std::ostream& out_;
  int depth_ = 0;
};

/// Prints an option struct (or the whole configuration) as YAML.
template <class S>
void print_yaml(std::ostream& out, S options) {
  YamlPrinter p(out);
  options.visit(p);
}

}  // namespace aquaev::params
