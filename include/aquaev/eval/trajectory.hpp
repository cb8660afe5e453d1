#pragma once
/// \file Trajectory files: TUM text (`t tx ty tz qx qy qz qw`, seconds) and EuRoC ground-truth CSV
/// (`#timestamp [ns], p_RS_R_x [m], p_RS_R_y, p_RS_R_z, q_RS_w [], q_RS_x, q_RS_y, q_RS_z, ...`).
/// Stamps are parsed from the decimal text to exact integer nanoseconds (no double rounding).
/// See docs/evaluation.md.

#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "aquaev/core/types.hpp"

namespace aquaev::eval {

/// Poses in file order (readers keep the order; evaluation does not require sorted stamps).
using Trajectory = std::vector<PoseStamped>;

/// Sum of the distances between consecutive positions [m] (0 for fewer than two poses).
double path_length(const Trajectory& t);

/// The trajectory file layouts that are read and written.
enum class TrajectoryFormat { kTum, kEuroc };

/// "tum" or "euroc".
std::string_view format_name(TrajectoryFormat f);

/// Parses a decimal number (optional sign, digits, optional '.', optional exponent) given in units
/// of 10^-decimals (9: seconds -> ns; 0: already ns) to the nearest integer, exactly.
/// Returns nullopt when the text is not such a number or its value does not fit in int64.
std::optional<TimeNs> parse_decimal_ns(std::string_view text, int decimals);

/// Formats a stamp as seconds with 9 decimals ("1403636580.838555000", "-0.000000001").
std::string format_seconds(TimeNs t_ns);

/// Reads TUM lines from a stream; `name` is used in messages as `name:line`.
/// Blank lines and lines starting with '#' are skipped; fields are separated by spaces or tabs.
Trajectory parse_tum(std::istream& in, const std::string& name);
/// Reads EuRoC CSV lines from a stream (comma separated, >= 8 columns, '#' lines skipped).
Trajectory parse_euroc(std::istream& in, const std::string& name);

/// Format by extension (.csv -> EuRoC; .txt/.tum -> TUM), else by the first data line
/// (commas -> EuRoC, otherwise TUM). Throws InputError when the file cannot be opened.
TrajectoryFormat detect_format(const std::string& path);

/// Reads a TUM file. Throws InputError naming `file:line` on a malformed row, and when the file is
/// missing, unreadable or has no poses.
Trajectory read_tum(const std::string& path);
/// Reads a EuRoC CSV file (same error policy as read_tum).
Trajectory read_euroc(const std::string& path);
/// Reads a trajectory in the given format, or the detected one.
Trajectory read_trajectory(const std::string& path,
                           std::optional<TrajectoryFormat> format = std::nullopt);

/// Writes TUM: `%.9f tx ty tz qx qy qz qw`, single spaces, 9 significant decimals for values.
void write_tum(std::ostream& out, const Trajectory& traj);
/// Writes EuRoC CSV with its header line (ns stamps, w-first quaternion).
void write_euroc(std::ostream& out, const Trajectory& traj);
/// Writes a file in the given format; throws InputError when it cannot be written.
void write_trajectory(const std::string& path, const Trajectory& traj, TrajectoryFormat format);

}  // namespace aquaev::eval
