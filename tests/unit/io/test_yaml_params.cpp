#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "aquaev/io/yaml_params.hpp"

namespace aquaev {
namespace {

enum class Mode { kPrior, kNone };

struct Inner {
  int max_features = 250;
  double eps_fb_px = 0.5;
  Mode mode = Mode::kPrior;
  template <class V>
  void visit(V& v) {
    v("max_features", max_features, params::positive());
    v("eps_fb_px", eps_fb_px, params::positive());
    params::choice(v, "mode", mode, {{"prior", Mode::kPrior}, {"none", Mode::kNone}});
  }
  friend bool operator==(const Inner&, const Inner&) = default;
};

struct Outer {
  Inner frontend;
  std::string name = "default";
  std::vector<double> taus{0.02, 0.05};
  bool serial = false;
  template <class V>
  void visit(V& v) {
    v.section("frontend", frontend);
    v("name", name);
    v("taus", taus, params::positive());
    v("serial", serial);
  }
  friend bool operator==(const Outer&, const Outer&) = default;
};

std::string error_of(const std::string& yaml) {
  Outer o;
  try {
    io::load_yaml_string(yaml, o);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(YamlParams, AbsentKeysKeepDefaults) {
  Outer o;
  io::load_yaml_string("frontend:\n  max_features: 100\n", o);
  EXPECT_EQ(o.frontend.max_features, 100);
  EXPECT_DOUBLE_EQ(o.frontend.eps_fb_px, 0.5);
  EXPECT_EQ(o.name, "default");
}

TEST(YamlParams, WrongTypeNamesKeyPath) {
  EXPECT_EQ(error_of("frontend:\n  max_features: abc\n"),
            "frontend.max_features: expected a positive integer, got \"abc\"");
  EXPECT_EQ(error_of("frontend:\n  max_features: 2.5\n"),
            "frontend.max_features: expected a positive integer, got \"2.5\"");
  EXPECT_EQ(error_of("serial: maybe\n"), "serial: expected true or false, got \"maybe\"");
  EXPECT_EQ(error_of("frontend: 3\n"), "frontend: expected a map of options, got \"3\"");
}

TEST(YamlParams, OutOfRangeNamesKeyPath) {
  EXPECT_EQ(error_of("frontend:\n  max_features: 0\n"),
            "frontend.max_features: expected a positive integer, got \"0\"");
  EXPECT_EQ(error_of("frontend:\n  eps_fb_px: -1\n"),
            "frontend.eps_fb_px: expected a positive number, got \"-1\"");
  EXPECT_EQ(error_of("taus: [0.1, -2]\n"), "taus: expected a list of numbers positive, got \"-2\"");
}

TEST(YamlParams, UnknownKeysAreErrors) {
  const auto e = error_of("frontend:\n  max_featurs: 3\n");
  EXPECT_NE(e.find("frontend.max_featurs: unknown key"), std::string::npos) << e;
  EXPECT_NE(e.find("max_features"), std::string::npos) << e;
  EXPECT_NE(error_of("bogus: 1\n").find("bogus: unknown key"), std::string::npos);
}

TEST(YamlParams, ChoiceRejectsUnknownNames) {
  EXPECT_EQ(error_of("frontend:\n  mode: fancy\n"),
            "frontend.mode: expected one of prior, none, got \"fancy\"");
  Outer o;
  io::load_yaml_string("frontend:\n  mode: none\n", o);
  EXPECT_EQ(o.frontend.mode, Mode::kNone);
}

TEST(YamlParams, PrintedConfigReadsBackEqual) {
  Outer o;
  o.frontend.max_features = 7;
  o.frontend.mode = Mode::kNone;
  o.name = "with \"quotes\"";
  o.taus = {0.001, 0.25, 3.0};
  o.serial = true;
  std::ostringstream s;
  params::print_yaml(s, o);
  Outer back;
  io::load_yaml_string(s.str(), back);
  EXPECT_EQ(back, o) << s.str();
}

TEST(YamlParams, InvalidYamlIsConfigError) {
  EXPECT_NE(error_of("frontend: [1, 2\n").find("not valid YAML"), std::string::npos);
}

}  // namespace
}  // namespace aquaev

namespace aquaev {
namespace {

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + "/aquaev_yaml_" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(YamlParamsFile, MessagesNameFileAndLine) {
  const auto path = write_temp("bad.yaml",
                               "# a comment line\nfrontend:\n  eps_fb_px: 0.7  # inline comment\n"
                               "  max_features: abc\n");
  Outer o;
  try {
    io::load_yaml_file(path, o);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              path + ":4: frontend.max_features: expected a positive integer, got \"abc\"");
  }
  const auto unknown = write_temp("unknown.yaml", "serial: true\n\nfrontend:\n  max_featurs: 3\n");
  try {
    io::load_yaml_file(unknown, o);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(unknown + ":4: frontend.max_featurs: unknown key"),
              std::string::npos)
        << e.what();
  }
}

TEST(YamlParamsFile, CommentsAreAcceptedAndMissingFileIsInputError) {
  const auto path = write_temp("ok.yaml", "# header\n\nfrontend:  # section\n  max_features: 9\n");
  Outer o;
  io::load_yaml_file(path, o);
  EXPECT_EQ(o.frontend.max_features, 9);
  EXPECT_THROW(io::load_yaml_file(testing::TempDir() + "/aquaev_yaml_none.yaml", o), InputError);
}

}  // namespace
}  // namespace aquaev
