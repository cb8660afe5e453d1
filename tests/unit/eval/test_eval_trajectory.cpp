#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "aquaev/core/error.hpp"
#include "aquaev/eval/trajectory.hpp"

namespace aquaev::eval {
namespace {

using ::testing::HasSubstr;

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no InputError>";
}

Trajectory tum(const std::string& text) {
  std::istringstream in(text);
  return parse_tum(in, "t.txt");
}

Trajectory euroc(const std::string& text) {
  std::istringstream in(text);
  return parse_euroc(in, "d.csv");
}

std::filesystem::path temp_file(const std::string& name, const std::string& content) {
  const auto p = std::filesystem::temp_directory_path() / name;
  std::ofstream(p) << content;
  return p;
}

TEST(EvalTrajectory, DecimalStampsAreExactAtEpochScale) {
  // A double cannot hold this stamp (spacing ~238 ns at 1.4e9 s); the parser must.
  EXPECT_EQ(parse_decimal_ns("1403636580.838555648", 9), 1403636580838555648LL);
  EXPECT_EQ(parse_decimal_ns("1403636580.838555649", 9), 1403636580838555649LL);
  EXPECT_EQ(parse_decimal_ns("1403636580.8", 9), 1403636580800000000LL);
  EXPECT_EQ(parse_decimal_ns("1403636580", 9), 1403636580000000000LL);
  EXPECT_EQ(parse_decimal_ns("0.000000001", 9), 1);
  EXPECT_EQ(parse_decimal_ns("-1.5", 9), -1500000000LL);
  EXPECT_EQ(parse_decimal_ns("+2.", 9), 2000000000LL);
  EXPECT_EQ(parse_decimal_ns(".25", 9), 250000000LL);
  // More than 9 decimals: rounded to the nearest ns (half away from zero).
  EXPECT_EQ(parse_decimal_ns("1.0000000004", 9), 1000000000LL);
  EXPECT_EQ(parse_decimal_ns("1.0000000005", 9), 1000000001LL);
  EXPECT_EQ(parse_decimal_ns("-1.0000000005", 9), -1000000001LL);
  EXPECT_EQ(parse_decimal_ns("0.0000000004", 9), 0);
  EXPECT_EQ(parse_decimal_ns("0.0000000005", 9), 1);
  // Exponents shift the point exactly.
  EXPECT_EQ(parse_decimal_ns("1.403636580838555648e9", 9), 1403636580838555648LL);
  EXPECT_EQ(parse_decimal_ns("5e-9", 9), 5);
  EXPECT_EQ(parse_decimal_ns("15E-1", 9), 1500000000LL);
  // ns units (EuRoC).
  EXPECT_EQ(parse_decimal_ns("1403636580838555648", 0), 1403636580838555648LL);
  EXPECT_EQ(parse_decimal_ns("9223372036854775807", 0), 9223372036854775807LL);
  for (const char* bad :
       {"", "-", ".", "abc", "1.2.3", "1e", "1e+", "0x10", "nan", "inf", "1 2", "1e30"}) {
    EXPECT_FALSE(parse_decimal_ns(bad, 9).has_value()) << bad;
  }
  EXPECT_FALSE(parse_decimal_ns("9223372036854775808", 0).has_value());  // INT64_MAX + 1
}

TEST(EvalTrajectory, FormatSecondsHasNineDecimals) {
  EXPECT_EQ(format_seconds(1403636580838555648LL), "1403636580.838555648");
  EXPECT_EQ(format_seconds(0), "0.000000000");
  EXPECT_EQ(format_seconds(5), "0.000000005");
  EXPECT_EQ(format_seconds(-1500000000LL), "-1.500000000");
  EXPECT_EQ(format_seconds(-1), "-0.000000001");
}

TEST(EvalTrajectory, TumParsesSkipsCommentsAndNormalisesQuaternions) {
  const Trajectory t =
      tum("# timestamp tx ty tz qx qy qz qw\n"
          "\n"
          "1403636580.838555648 1 2 3 0 0 0 2\n"
          "  \t\n"
          "1403636580.848555648\t-1.5 0.25 1e-3 0 0 1 1\r\n");
  ASSERT_EQ(t.size(), 2U);
  EXPECT_EQ(t[0].t_ns, 1403636580838555648LL);
  EXPECT_EQ(t[0].p_w_b, Eigen::Vector3d(1, 2, 3));
  EXPECT_DOUBLE_EQ(t[0].q_w_b.w(), 1.0);  // (0,0,0,2) normalised
  EXPECT_EQ(t[1].t_ns, 1403636580848555648LL);
  EXPECT_DOUBLE_EQ(t[1].p_w_b.z(), 1e-3);
  EXPECT_NEAR(t[1].q_w_b.z(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(t[1].q_w_b.w(), std::sqrt(0.5), 1e-15);
}

TEST(EvalTrajectory, TumMalformedRowsNameFileAndLine) {
  EXPECT_THAT(message_of([] { tum("# c\n1 2 3 4 5 6 7\n"); }),
              HasSubstr("t.txt:2: expected 8 columns"));
  EXPECT_THAT(message_of([] { tum("1 2 3 4 5 6 7 8 9\n"); }), HasSubstr("found 9"));
  EXPECT_THAT(message_of([] { tum("1 0 0 0 0 0 0 1\n2 0 x 0 0 0 0 1\n"); }),
              HasSubstr("t.txt:2: ty is not a number ('x')"));
  EXPECT_THAT(message_of([] { tum("1 nan 0 0 0 0 0 1\n"); }),
              HasSubstr("t.txt:1: tx is not finite"));
  EXPECT_THAT(message_of([] { tum("1 0 0 0 0 0 inf 1\n"); }), HasSubstr("qz is not finite"));
  EXPECT_THAT(message_of([] { tum("1 0 0 1e999 0 0 0 1\n"); }), HasSubstr("tz"));
  EXPECT_THAT(message_of([] { tum("1 0 0 0 0 0 0 0\n"); }),
              HasSubstr("t.txt:1: quaternion cannot be normalised"));
  EXPECT_THAT(message_of([] { tum("abc 0 0 0 0 0 0 1\n"); }),
              HasSubstr("t.txt:1: timestamp is not a number"));
}

TEST(EvalTrajectory, EurocParsesExtraColumnsAndWFirstQuaternion) {
  const Trajectory t = euroc(
      "#timestamp [ns], p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], "
      "q_RS_y [], q_RS_z [], v_RS_R_x [m s^-1]\n"
      "1403636580838555648,4.688319,-1.786938,0.783338,0.534108,-0.153029,-0.827383,-0.082152,"
      "-0.027876\n"
      "1403636580843555328, 1, 2, 3, 0, 1, 0, 0\n");
  ASSERT_EQ(t.size(), 2U);
  EXPECT_EQ(t[0].t_ns, 1403636580838555648LL);
  EXPECT_DOUBLE_EQ(t[0].p_w_b.x(), 4.688319);
  const Eigen::Quaterniond q =
      Eigen::Quaterniond(0.534108, -0.153029, -0.827383, -0.082152).normalized();
  EXPECT_NEAR(t[0].q_w_b.angularDistance(q), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(t[1].q_w_b.x(), 1.0);
  EXPECT_THAT(message_of([] { euroc("1,2,3,4,5,6,7\n"); }),
              HasSubstr("d.csv:1: expected at least 8"));
  EXPECT_THAT(message_of([] { euroc("1,0,0,0,1,0,0,zz\n"); }), HasSubstr("d.csv:1: q_z"));
  EXPECT_THAT(message_of([] { euroc("1.5e,0,0,0,1,0,0,0\n"); }), HasSubstr("timestamp"));
}

TEST(EvalTrajectory, RoundTripIsExact) {
  Trajectory t;
  for (int i = 0; i < 20; ++i) {
    PoseStamped p;
    p.t_ns = 1403636580838555648LL + i * 4999999LL;
    p.p_w_b = Eigen::Vector3d(0.1 * i, -1.0 / 3.0 * i, 1e-7 * i * i);
    p.q_w_b =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.37 * i, Eigen::Vector3d(1, 2, 3).normalized()));
    t.push_back(p);
  }
  for (TrajectoryFormat f : {TrajectoryFormat::kTum, TrajectoryFormat::kEuroc}) {
    std::ostringstream out;
    f == TrajectoryFormat::kTum ? write_tum(out, t) : write_euroc(out, t);
    std::istringstream in(out.str());
    const Trajectory back = f == TrajectoryFormat::kTum ? parse_tum(in, "x") : parse_euroc(in, "x");
    ASSERT_EQ(back.size(), t.size());
    for (std::size_t k = 0; k < t.size(); ++k) {
      EXPECT_EQ(back[k].t_ns, t[k].t_ns);
      EXPECT_EQ(back[k].p_w_b, t[k].p_w_b);
      EXPECT_NEAR(back[k].q_w_b.angularDistance(t[k].q_w_b), 0.0, 1e-15);
    }
  }
  std::ostringstream out;
  write_tum(out, {t[0]});
  EXPECT_EQ(out.str().substr(0, 21), "1403636580.838555648 ");
  EXPECT_EQ(out.str().find("  "), std::string::npos);  // single spaces
}

TEST(EvalTrajectory, FilesDetectionAndErrors) {
  const auto tum_path = temp_file("aquaev_eval_traj.txt", "0.1 0 0 0 0 0 0 1\n");
  const auto csv_path = temp_file("aquaev_eval_traj.csv", "#h\n100,0,0,0,1,0,0,0\n");
  const auto noext = temp_file("aquaev_eval_traj_noext", "# x\n100,0,0,0,1,0,0,0\n");
  const auto empty = temp_file("aquaev_eval_empty.txt", "# only a comment\n\n");
  EXPECT_EQ(detect_format(tum_path.string()), TrajectoryFormat::kTum);
  EXPECT_EQ(detect_format(csv_path.string()), TrajectoryFormat::kEuroc);
  EXPECT_EQ(detect_format(noext.string()), TrajectoryFormat::kEuroc);
  EXPECT_EQ(read_trajectory(tum_path.string()).at(0).t_ns, 100000000);
  EXPECT_EQ(read_trajectory(csv_path.string()).at(0).t_ns, 100);
  EXPECT_EQ(read_trajectory(noext.string()).at(0).t_ns, 100);
  EXPECT_THAT(message_of([&] { read_trajectory(empty.string()); }),
              HasSubstr("trajectory has no poses"));
  EXPECT_THAT(message_of([] { read_trajectory("/nonexistent/aquaev/gt.txt"); }),
              HasSubstr("cannot open trajectory file '/nonexistent/aquaev/gt.txt'"));
  EXPECT_THAT(message_of([] { read_tum(std::filesystem::temp_directory_path().string()); }),
              HasSubstr("is a directory"));
  EXPECT_THROW(write_trajectory("/nonexistent/aquaev/x.txt", {}, TrajectoryFormat::kTum),
               InputError);
  const auto out = std::filesystem::temp_directory_path() / "aquaev_eval_written.csv";
  write_trajectory(out.string(), read_tum(tum_path.string()), TrajectoryFormat::kEuroc);
  EXPECT_EQ(read_euroc(out.string()).at(0).t_ns, 100000000);
  for (const auto& p : {tum_path, csv_path, noext, empty, out}) std::filesystem::remove(p);
}

}  // namespace
}  // namespace aquaev::eval
