#include "aquaev/io/yaml_params.hpp"

#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

namespace aquaev::io {

namespace {

std::string show(const YAML::Node& n) {
  if (n.IsScalar()) return fmt::format("\"{}\"", n.Scalar());
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a map";
  return "nothing";
}

std::string join(const std::vector<std::string>& items) {
  std::string r;
  for (std::size_t i = 0; i < items.size(); ++i) r += (i ? ", " : "") + items[i];
  return r;
}

}  // namespace

struct YamlParamReader::Impl {
  std::string source;
  bool from_file = false;  // messages then start with "FILE:LINE: "
  struct Level {
    YAML::Node map;
    std::string path;                // "frontend.klt" ("" at the top)
    std::set<std::string> consumed;  // keys visited at this level
  };
  std::vector<Level> stack;

  std::string path_of(std::string_view key) const {
    const auto& p = stack.back().path;
    return p.empty() ? std::string(key) : p + "." + std::string(key);
  }

  /// The node of `key` at the current level, or an undefined node when absent.
  YAML::Node find(std::string_view key) {
    auto& level = stack.back();
    level.consumed.insert(std::string(key));
    if (!level.map || !level.map.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    YAML::Node n = level.map[std::string(key)];
    return n;
  }

  /// "FILE:LINE: " for a file source (line of `n`, 1-based), "" for text given in code.
  [[nodiscard]] std::string where(const YAML::Node& n) const {
    if (!from_file) return {};
    const auto mark = n.Mark();
    if (mark.is_null()) return source + ": ";
    return fmt::format("{}:{}: ", source, mark.line + 1);
  }

  [[noreturn]] void fail(std::string_view key, const std::string& expected, const YAML::Node& n) {
    throw ConfigError(
        fmt::format("{}{}: expected {}, got {}", where(n), path_of(key), expected, show(n)));
  }

  void check_unknown(const Level& level) const {
    if (!level.map || !level.map.IsMap()) return;
    for (const auto& kv : level.map) {
      const auto key = kv.first.as<std::string>();
      if (level.consumed.count(key) == 0) {
        std::vector<std::string> known(level.consumed.begin(), level.consumed.end());
        const std::string path = level.path.empty() ? key : level.path + "." + key;
        throw ConfigError(
            fmt::format("{}{}: unknown key (known here: {})", where(kv.first), path, join(known)));
      }
    }
  }

  template <class T>
  bool scalar(std::string_view key, T& out, const YAML::Node& n, const std::string& expected) {
    if (!n.IsScalar()) fail(key, expected, n);
    try {
      out = n.as<T>();
    } catch (const YAML::Exception&) {
      fail(key, expected, n);
    }
    return true;
  }

  template <class T>
  void integer(std::string_view key, T& v, const params::Range& r);
};

YamlParamReader::YamlParamReader(const std::string& text, std::string source)
    : impl_(std::make_unique<Impl>()) {
  impl_->source = std::move(source);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(fmt::format("{}: not valid YAML: {}", impl_->source, e.what()));
  }
  if (root && !root.IsNull() && !root.IsMap()) {
    throw ConfigError(
        fmt::format("{}: expected a map of sections at the top level", impl_->source));
  }
  impl_->stack.push_back({root, "", {}});
}

YamlParamReader::~YamlParamReader() = default;

YamlParamReader YamlParamReader::from_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("cannot read configuration file '{}'", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return YamlParamReader(ss.str(), path, FileTag{});
}

YamlParamReader::YamlParamReader(const std::string& text, std::string path, FileTag)
    : YamlParamReader(text, std::move(path)) {
  impl_->from_file = true;
}

namespace {
std::string integer_expected(const params::Range& r) {
  const auto d = r.describe();
  if (d == "positive") return "a positive integer";
  if (d == "non-negative") return "a non-negative integer";
  return d.empty() ? "an integer" : "an integer " + d;
}
std::string number_expected(const params::Range& r) {
  const auto d = r.describe();
  if (d == "positive" || d == "non-negative") return "a " + d + " number";
  return d.empty() ? "a number" : "a number " + d;
}
}  // namespace

template <class T>
void YamlParamReader::Impl::integer(std::string_view key, T& v, const params::Range& r) {
  auto n = find(key);
  if (!n) return;
  const auto expected = integer_expected(r);
  long long tmp = 0;
  scalar(key, tmp, n, expected);
  if (!r.contains(static_cast<double>(tmp)) ||
      tmp < static_cast<long long>(std::numeric_limits<T>::min()) ||
      tmp > static_cast<long long>(std::numeric_limits<T>::max())) {
    fail(key, expected, n);
  }
  v = static_cast<T>(tmp);
}

void YamlParamReader::operator()(std::string_view key, bool& v) {
  auto n = impl_->find(key);
  if (!n) return;
  impl_->scalar(key, v, n, "true or false");
}

void YamlParamReader::operator()(std::string_view key, int& v, const params::Range& r) {
  impl_->integer(key, v, r);
}
void YamlParamReader::operator()(std::string_view key, std::int64_t& v, const params::Range& r) {
  impl_->integer(key, v, r);
}

void YamlParamReader::operator()(std::string_view key, double& v, const params::Range& r) {
  auto n = impl_->find(key);
  if (!n) return;
  const auto expected = number_expected(r);
  double tmp = 0;
  impl_->scalar(key, tmp, n, expected);
  if (!r.contains(tmp)) impl_->fail(key, expected, n);
  v = tmp;
}

void YamlParamReader::operator()(std::string_view key, std::string& v) {
  auto n = impl_->find(key);
  if (!n) return;
  impl_->scalar(key, v, n, "a string");
}

void YamlParamReader::operator()(std::string_view key, std::vector<double>& v,
                                 const params::Range& r) {
  auto n = impl_->find(key);
  if (!n) return;
  std::string expected = "a list of numbers";
  if (!r.unbounded()) expected.append(" ").append(r.describe());
  if (!n.IsSequence()) impl_->fail(key, expected, n);
  std::vector<double> tmp;
  for (const auto& e : n) {
    double x = 0;
    impl_->scalar(key, x, e, expected);
    if (!r.contains(x)) impl_->fail(key, expected, e);
    tmp.push_back(x);
  }
  v = std::move(tmp);
}

void YamlParamReader::operator()(std::string_view key, std::vector<std::string>& v) {
  auto n = impl_->find(key);
  if (!n) return;
  if (!n.IsSequence()) impl_->fail(key, "a list of strings", n);
  std::vector<std::string> tmp;
  for (const auto& e : n) {
    std::string x;
    impl_->scalar(key, x, e, "a list of strings");
    tmp.push_back(x);
  }
  v = std::move(tmp);
}

void YamlParamReader::choice(std::string_view key, std::string& name,
                             const std::vector<std::string>& allowed) {
  auto n = impl_->find(key);
  if (!n) return;
  const auto expected = "one of " + join(allowed);
  std::string tmp;
  impl_->scalar(key, tmp, n, expected);
  bool ok = false;
  for (const auto& a : allowed) ok = ok || a == tmp;
  if (!ok) impl_->fail(key, expected, n);
  name = tmp;
}

bool YamlParamReader::enter(std::string_view key) {
  auto n = impl_->find(key);
  if (!n || n.IsNull()) return false;
  if (!n.IsMap()) impl_->fail(key, "a map of options", n);
  impl_->stack.push_back({n, impl_->path_of(key), {}});
  return true;
}

void YamlParamReader::leave() {
  impl_->check_unknown(impl_->stack.back());
  impl_->stack.pop_back();
}

void YamlParamReader::finish() { impl_->check_unknown(impl_->stack.front()); }

}  // namespace aquaev::io
