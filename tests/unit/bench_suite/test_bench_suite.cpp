// `aquaev bench suite` helpers on tiny fake run folders: configurations, resume rule, run
// classification, tables, CSV parsing, HTML/base64, and the child-process runner.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "aquaev/io/yaml_params.hpp"
#include "aquaev/pipeline/config.hpp"

#include "suite/runner.hpp"
#include "suite/suite.hpp"

namespace fs = std::filesystem;
using namespace aquaev;

namespace {

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("aquaev_suite_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
             "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  [[nodiscard]] const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

std::string summary(double rmse, double sd, int reinit) {
  return "{\"frames\": 100, \"poses\": 90, \"duration_s\": 8.0, \"processing_s\": 6.0, "
         "\"realtime_factor\": 0.75, \"reinitialisations\": " +
         std::to_string(reinit) + ", \"ate_rmse_m\": " + std::to_string(rmse) +
         ", \"ate_std_m\": " + std::to_string(sd) + ", \"gt_path_length_m\": 4.0}";
}

}  // namespace

TEST(BenchSuite, PaperConfigsLoadAsTheirTableIColumns) {
  TempDir dir;
  const auto configs = suite::paper_configs();
  ASSERT_EQ(configs.size(), 8u);
  int in_table = 0;
  for (const auto& c : configs) {
    in_table += c.in_table ? 1 : 0;
    const fs::path file = dir.path() / (c.name + ".yaml");
    write(file, c.yaml);
    pipeline::Config cfg;
    io::load_yaml_file(file.string(), cfg);  // throws on an unknown key
    const pipeline::Config defaults;
    if (c.name == "full") {
      EXPECT_EQ(cfg, defaults);
      continue;
    }
    EXPECT_FALSE(cfg.pipeline.adaptive_tau) << c.name;
    const bool esio = c.name.rfind("esio", 0) == 0;
    EXPECT_EQ(cfg.frontend.stereo.prior,
              esio ? frontend::PriorMode::kNone : frontend::PriorMode::kAdaptive)
        << c.name;
    // ESIO's stereo KLT (VINS-Fusion: 21 px, 3 levels) for the baselines, ours otherwise.
    EXPECT_EQ(cfg.frontend.stereo.klt.win_size, esio ? 21 : defaults.frontend.stereo.klt.win_size)
        << c.name;
    EXPECT_EQ(cfg.frontend.stereo.klt.max_level, esio ? 3 : defaults.frontend.stereo.klt.max_level)
        << c.name;
    const bool first_only = esio || c.name == "ours_50_first_only";
    EXPECT_EQ(cfg.backend.triangulation.mode, first_only ? backend::TriangulationMode::kFirstOnly
                                                         : backend::TriangulationMode::kLatestFirst)
        << c.name;
    const double tau = std::stod(c.name.substr(5, 2));
    EXPECT_DOUBLE_EQ(cfg.representation.tau.tau_init_ms, tau) << c.name;
  }
  EXPECT_EQ(in_table, 7);
}

TEST(BenchSuite, SplitListAndRunDir) {
  EXPECT_EQ(suite::split_list(" S01, S05,,S10 "), (std::vector<std::string>{"S01", "S05", "S10"}));
  EXPECT_TRUE(suite::split_list("").empty());
  EXPECT_EQ(suite::run_dir("/x", {"S05", "full", true, true}), fs::path("/x/runs/S05/full_imu"));
  EXPECT_EQ(suite::run_dir("/x", {"S05", "esio_20", false, false}),
            fs::path("/x/runs/S05/esio_20_noimu_rt"));
}

TEST(BenchSuite, ResumeSkipsFinishedAndCrashedRunsOnly) {
  TempDir dir;
  const fs::path run = dir.path() / "r";
  fs::create_directories(run);
  EXPECT_FALSE(suite::run_done(run));  // nothing yet
  suite::write_status(run, {0, 3.0});
  EXPECT_FALSE(suite::run_done(run));  // exit 0 without a summary: redo
  suite::write_status(run, {-11, 3.0});
  EXPECT_TRUE(suite::run_done(run));         // a recorded crash is not retried...
  EXPECT_FALSE(suite::run_done(run, true));  // ...unless asked
  write(run / "summary.json", summary(0.1, 0.05, 0));
  EXPECT_TRUE(suite::run_done(run, true));
  const auto st = suite::read_status(run);
  ASSERT_TRUE(st.has_value());
  EXPECT_EQ(st->exit_code, -11);
  EXPECT_DOUBLE_EQ(st->wall_s, 3.0);
}

TEST(BenchSuite, ReadRunClassifiesFailures) {
  TempDir dir;
  const suite::RunSpec spec{"S01", "full", true, true};
  const fs::path ok = dir.path() / "ok", reinit = dir.path() / "reinit",
                 noate = dir.path() / "noate", crash = dir.path() / "crash",
                 missing = dir.path() / "missing";
  write(ok / "summary.json", summary(0.123, 0.045, 0));
  write(reinit / "summary.json", summary(0.2, 0.1, 2));
  write(noate / "summary.json", "{\"frames\": 10, \"poses\": 0, \"reinitialisations\": 0}");
  fs::create_directories(crash);
  suite::write_status(crash, {-6, 1.0});

  const auto r_ok = suite::read_run(ok, spec);
  EXPECT_TRUE(r_ok.present);
  EXPECT_FALSE(r_ok.failed);
  EXPECT_NEAR(*r_ok.rmse_m, 0.123, 1e-9);
  EXPECT_NEAR(*r_ok.sd_m, 0.045, 1e-9);
  EXPECT_NEAR(r_ok.rtf, 0.75, 1e-12);
  EXPECT_EQ(r_ok.frames, 100);

  const auto r_re = suite::read_run(reinit, spec);
  EXPECT_TRUE(r_re.failed);
  EXPECT_NE(r_re.reason.find("re-initialised 2x"), std::string::npos);
  EXPECT_TRUE(r_re.rmse_m.has_value());  // kept for the bracketed figure

  const auto r_na = suite::read_run(noate, spec);
  EXPECT_TRUE(r_na.failed);
  EXPECT_EQ(r_na.reason, "no ATE");

  const auto r_cr = suite::read_run(crash, spec);
  EXPECT_TRUE(r_cr.failed);
  EXPECT_NE(r_cr.reason.find("signal 6"), std::string::npos);

  const fs::path sparse = dir.path() / "sparse";
  write(sparse / "summary.json",
        "{\"frames\": 100, \"poses\": 9, \"reinitialisations\": 0, \"ate_rmse_m\": 0.001}");
  const auto r_sp = suite::read_run(sparse, spec);
  EXPECT_TRUE(r_sp.failed);
  EXPECT_EQ(r_sp.reason, "poses on 9 % of frames");
  EXPECT_FALSE(suite::read_run(sparse, spec, 0.05).failed);
  // With the time the poses cover (summary.json coverage) that decides, not poses per frame: a
  // run whose frame rate follows the image motion has few poses per packet but covers its time.
  const fs::path timed = dir.path() / "timed";
  write(timed / "summary.json",
        "{\"frames\": 100, \"poses\": 9, \"coverage\": 0.97, \"reinitialisations\": 0, "
        "\"ate_rmse_m\": 0.001}");
  const auto r_ti = suite::read_run(timed, spec);
  EXPECT_FALSE(r_ti.failed) << r_ti.reason;
  EXPECT_NEAR(*r_ti.coverage, 0.97, 1e-12);
  const fs::path gappy = dir.path() / "gappy";
  write(gappy / "summary.json",
        "{\"frames\": 100, \"poses\": 90, \"coverage\": 0.3, \"reinitialisations\": 0, "
        "\"ate_rmse_m\": 0.001}");
  const auto r_ga = suite::read_run(gappy, spec);
  EXPECT_TRUE(r_ga.failed);
  EXPECT_EQ(r_ga.reason, "poses on 30 % of the time");

  const auto r_mi = suite::read_run(missing, spec);
  EXPECT_FALSE(r_mi.present);
  EXPECT_TRUE(r_mi.failed);
}

TEST(BenchSuite, AblationTableMarksBestAndFailures) {
  std::vector<suite::RunResult> results;
  auto add = [&](const std::string& s, const std::string& c, bool imu, double rmse, bool failed) {
    suite::RunResult r;
    r.spec = {s, c, imu, true};
    r.present = true;
    r.rmse_m = rmse;
    r.sd_m = rmse / 2;
    r.failed = failed;
    if (failed) r.reason = "re-initialised 1x";
    results.push_back(r);
  };
  add("S01", "esio_50", true, 0.2, false);
  add("S01", "full", true, 0.1, false);
  add("S02", "esio_50", true, 0.05, true);  // failed: not best even though lowest
  add("S02", "full", true, 0.3, false);
  add("S01", "full", false, 0.9, false);  // other IMU setting: not in this table
  auto configs = suite::paper_configs();
  std::vector<suite::SuiteConfig> two{configs[1], configs[6]};
  ASSERT_EQ(two[0].name, "esio_50");
  ASSERT_EQ(two[1].name, "full");
  const std::string md = suite::ablation_markdown(results, {"S01", "S02", "S03"}, two, true);
  EXPECT_NE(md.find("| Scenario | esio_50 | full |"), std::string::npos) << md;
  EXPECT_NE(md.find("| S01 | 0.200 / 0.100 | **0.100 / 0.050** |"), std::string::npos) << md;
  EXPECT_NE(md.find("| S02 | ✗ R1 (0.050 / 0.025) | **0.300 / 0.150** |"), std::string::npos) << md;
  EXPECT_NE(md.find("| S03 | – | – |"), std::string::npos) << md;
  EXPECT_NE(md.find("| mean RMSE (successes) | 0.200 (n=1) | 0.200 (n=2) |"), std::string::npos)
      << md;
  EXPECT_NE(md.find("| failures | 1 | 0 |"), std::string::npos) << md;
  EXPECT_EQ(md.find("0.900"), std::string::npos) << md;

  results[0].failed = true;
  results[0].reason = "re-initialised 3x; poses on 4 % of frames";
  const std::string md2 = suite::ablation_markdown(results, {"S01"}, two, true);
  EXPECT_NE(md2.find("| S01 | ✗ R3; 4 % posed (0.200 / 0.100) | **0.100 / 0.050** |"),
            std::string::npos)
      << md2;
  results[0].failed = false;
  results[0].reason.clear();

  const std::string csv = suite::ablation_csv(results);
  EXPECT_NE(csv.find("S02,esio_50,1,1,failed,re-initialised 1x,0.050000,0.025000"),
            std::string::npos)
      << csv;
}

TEST(BenchSuite, CsvParsingAndTimingAverages) {
  TempDir dir;
  const fs::path a = dir.path() / "a.csv", b = dir.path() / "b.csv";
  write(a, "t_s,tracked,total_ms,bo_ms,failure\n1.0,1,10,0,\n1.1,0,99,0,\n1.2,1,20,5.5,x\n");
  write(b, "t_s,tracked,total_ms,bo_ms,failure\n2.0,1,30,0,\n");
  const auto csv = suite::read_csv(a);
  ASSERT_EQ(csv.rows.size(), 3u);
  EXPECT_EQ(csv.column("bo_ms"), 3);
  EXPECT_EQ(csv.column("nope"), -1);
  EXPECT_EQ(csv.rows[0].size(), 5u);  // trailing empty cell kept
  const auto t = csv.numbers("t_s");
  EXPECT_DOUBLE_EQ(t[2], 1.2);
  EXPECT_TRUE(std::isnan(csv.numbers("failure")[2]));

  const auto total = suite::average_column({a, b, dir.path() / "absent.csv"}, "whole frame",
                                           "total_ms", false, "test");
  EXPECT_EQ(total.samples, 3);  // the untracked row (99 ms) is left out
  EXPECT_DOUBLE_EQ(total.mean_ms, 20.0);
  const auto bo = suite::average_column({a, b}, "BO", "bo_ms", true, "test");
  EXPECT_EQ(bo.samples, 1);
  EXPECT_DOUBLE_EQ(bo.mean_ms, 5.5);
  const std::string md = suite::timing_markdown({total, bo});
  EXPECT_NE(md.find("| whole frame | 20.000 | 3 | test |"), std::string::npos) << md;
  EXPECT_THROW(suite::read_csv(dir.path() / "absent.csv"), InputError);
}

TEST(BenchSuite, MarkdownToHtmlAndBase64) {
  const std::string html =
      suite::markdown_to_html("# Title\n\ntext **bold**\n\n| a | b |\n|---|---:|\n| 1 | <2> |\n");
  EXPECT_NE(html.find("<h1>Title</h1>"), std::string::npos) << html;
  EXPECT_NE(html.find("<p>text <b>bold</b></p>"), std::string::npos) << html;
  EXPECT_NE(html.find("<tr><th>a</th><th>b</th></tr>"), std::string::npos) << html;
  EXPECT_NE(html.find("<tr><td>1</td><td>&lt;2&gt;</td></tr>"), std::string::npos) << html;
  EXPECT_EQ(html.find("---"), std::string::npos) << html;
  EXPECT_EQ(suite::base64(""), "");
  EXPECT_EQ(suite::base64("M"), "TQ==");
  EXPECT_EQ(suite::base64("Ma"), "TWE=");
  EXPECT_EQ(suite::base64("Man"), "TWFu");
  EXPECT_EQ(suite::base64(std::string("\xff\x00\x10", 3)), "/wAQ");
}

TEST(BenchSuite, RunnerReportsExitCodesAndLogs) {
  TempDir dir;
  std::vector<int> codes(3, 99);
  std::vector<suite::Job> jobs(3);
  jobs[0].argv = {"/bin/sh", "-c", "echo hello; exit 3"};
  jobs[1].argv = {"/bin/sh", "-c", "kill -9 $$"};
  jobs[2].argv = {"/nonexistent/program"};
  for (int i = 0; i < 3; ++i) {
    jobs[i].log = dir.path() / ("log" + std::to_string(i));
    jobs[i].on_exit = [&codes, i](int code, double wall) {
      codes[i] = code;
      EXPECT_GE(wall, 0.0);
    };
  }
  suite::run_jobs(jobs, 2);
  EXPECT_EQ(codes[0], 3);
  EXPECT_EQ(codes[1], -9);
  EXPECT_EQ(codes[2], 127);
  std::ifstream log(dir.path() / "log0");
  std::string line;
  std::getline(log, line);
  EXPECT_EQ(line, "hello");
}
