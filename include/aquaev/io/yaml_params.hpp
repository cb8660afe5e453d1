#pragma once
/// \file Reads option structs from YAML strictly: unknown keys, wrong types and out-of-range values
/// are ConfigError with the key's path, e.g. `my.yaml:12: frontend.max_features: expected a
/// positive integer, got "abc"` (file and line only when read from a file). Keys absent from the
/// file keep the struct's defaults. Comments are allowed anywhere. See docs/configuration.md.

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "aquaev/core/params.hpp"

namespace aquaev::io {

/// A visitor (see core/params.hpp) that assigns values from a YAML document.
class YamlParamReader {
 public:
  /// Parses YAML text; `source` names it in messages (a file path or "<string>").
  YamlParamReader(const std::string& text, std::string source);
  ~YamlParamReader();
  YamlParamReader(const YamlParamReader&) = delete;
  YamlParamReader& operator=(const YamlParamReader&) = delete;

  /// Reads a YAML file; a missing or unparsable file is an InputError naming it.
  static YamlParamReader from_file(const std::string& path);

  void operator()(std::string_view key, bool& v);
  void operator()(std::string_view key, int& v, const params::Range& r = {});
  void operator()(std::string_view key, std::int64_t& v, const params::Range& r = {});
  void operator()(std::string_view key, double& v, const params::Range& r = {});
  void operator()(std::string_view key, std::string& v);
  void operator()(std::string_view key, std::vector<double>& v, const params::Range& r = {});
  void operator()(std::string_view key, std::vector<std::string>& v);
  void choice(std::string_view key, std::string& name, const std::vector<std::string>& allowed);

  template <class S>
  void section(std::string_view key, S& sub) {
    if (!enter(key)) return;
    sub.visit(*this);
    leave();
  }

  /// Fails on keys of the current (top-level) map that no visit consumed. Call after visiting.
  void finish();

 private:
  struct FileTag {};
  /// As the public constructor; messages then start with "FILE:LINE: ".
  YamlParamReader(const std::string& text, std::string path, FileTag);
  bool enter(std::string_view key);
  void leave();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Loads `options` from a YAML file (keys absent from the file keep their current values).
template <class S>
void load_yaml_file(const std::string& path, S& options) {
  auto reader = YamlParamReader::from_file(path);
  options.visit(reader);
  reader.finish();
}

/// Loads `options` from YAML text (for tests and embedded defaults).
template <class S>
void load_yaml_string(const std::string& text, S& options) {
  YamlParamReader reader(text, "<string>");
  options.visit(reader);
  reader.finish();
}

}  // namespace aquaev::io
