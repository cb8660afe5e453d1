// config/default.yaml must be exactly what `aquaev config --print` prints for the built-in
// defaults (plus comment lines). When this fails, run scripts/update-default-config.sh.

#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "aquaev/core/params.hpp"
#include "aquaev/io/yaml_params.hpp"
#include "aquaev/pipeline/config.hpp"

namespace aquaev {
namespace {

const std::string kDefaultYaml = std::string(AQUAEV_SOURCE_DIR) + "/config/default.yaml";
const char* kHint = "config/default.yaml is out of date: run scripts/update-default-config.sh";

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string printed_defaults() {
  std::ostringstream s;
  params::print_yaml(s, pipeline::Config{});
  return s.str();
}

/// Every key path ("input.left_topic") of a YAML map, recursively.
void key_paths(const YAML::Node& n, const std::string& prefix, std::set<std::string>& out) {
  if (!n.IsMap()) return;
  for (const auto& kv : n) {
    const std::string path = prefix + kv.first.as<std::string>();
    out.insert(path);
    key_paths(kv.second, path + ".", out);
  }
}

/// The text without full-line comments and blank lines.
std::string without_comments(const std::string& text) {
  std::istringstream in(text);
  std::string r;
  for (std::string line; std::getline(in, line);) {
    const auto first = line.find_first_not_of(' ');
    if (first == std::string::npos || line[first] == '#') continue;
    r += line + "\n";
  }
  return r;
}

TEST(DefaultConfig, FileLoadsToDefaultConstructedConfig) {
  pipeline::Config loaded;
  // Absent keys keep their defaults, so this alone cannot see a key missing from the file: the
  // key-set test below does.
  ASSERT_NO_THROW(io::load_yaml_file(kDefaultYaml, loaded)) << kHint;
  EXPECT_TRUE(loaded == pipeline::Config{}) << kHint;
}

TEST(DefaultConfig, EveryPrintedKeyIsInTheFileAndViceVersa) {
  std::set<std::string> printed, file;
  key_paths(YAML::Load(printed_defaults()), "", printed);
  key_paths(YAML::LoadFile(kDefaultYaml), "", file);
  for (const auto& k : printed) EXPECT_TRUE(file.count(k)) << k << " missing. " << kHint;
  for (const auto& k : file) EXPECT_TRUE(printed.count(k)) << k << " is not an option. " << kHint;
}

TEST(DefaultConfig, FileIsThePrintedDefaultsPlusComments) {
  EXPECT_EQ(without_comments(read(kDefaultYaml)), printed_defaults()) << kHint;
}

TEST(DefaultConfig, PrintedDefaultsReadBackEqual) {
  // The printer must not lose precision or spell a value the reader rejects.
  pipeline::Config back;
  io::load_yaml_string(printed_defaults(), back);
  EXPECT_TRUE(back == pipeline::Config{});
}

}  // namespace
}  // namespace aquaev
