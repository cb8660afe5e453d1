#include "suite/suite.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "aquaev/core/error.hpp"

namespace aquaev::suite {

namespace fs = std::filesystem;

std::vector<SuiteConfig> paper_configs() {
  std::vector<SuiteConfig> c;
  auto fixed = [](const char* prior, const char* tri, int tau, const char* stereo_extra = "") {
    return fmt::format(
        "frontend:\n  stereo:\n    prior: {}\n{}backend:\n  triangulation:\n    mode: {}\n"
        "pipeline:\n  adaptive_tau: false\nrepresentation:\n  tau:\n    tau_init_ms: {}\n",
        prior, stereo_extra, tri, tau);
  };
  // ESIO's stereo KLT is VINS-Fusion's (21 px window, 3 pyramid levels): without a prior the
  // right-image search starts at the left position, and our 11 px / 2 levels cannot reach the
  // disparities of a 0.2 m baseline (S05, 8 s: 7.6 matches a frame and no initialisation, vs 104
  // and ATE 0.022 m with ESIO's settings; docs/benchmarks.md).
  const char* esio_stereo = "    klt:\n      win_size: 21\n      max_level: 3\n";
  for (int tau : {20, 50, 80}) {
    c.push_back({fmt::format("esio_{}", tau), fmt::format("ESIO-like {} ms", tau),
                 fixed("none", "first_only", tau, esio_stereo), true});
  }
  for (int tau : {20, 50, 80}) {
    c.push_back({fmt::format("ours_{}", tau), fmt::format("ours {} ms", tau),
                 fixed("adaptive", "latest_first", tau), true});
  }
  c.push_back(
      {"full", "full (auto tau)", "# the defaults: adaptive tau, prior, latest_first\n{}\n", true});
  c.push_back({"ours_50_first_only", "ours 50 ms, first_only triangulation",
               fixed("adaptive", "first_only", 50), false});
  return c;
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

fs::path run_dir(const fs::path& root, const RunSpec& spec) {
  return root / "runs" / spec.scenario /
         fmt::format("{}_{}{}", spec.config, spec.imu ? "imu" : "noimu", spec.serial ? "" : "_rt");
}

void write_status(const fs::path& dir, const RunStatus& status) {
  std::ofstream out(dir / "status.json");
  if (!out) throw InputError(fmt::format("cannot write '{}'", (dir / "status.json").string()));
  out << nlohmann::json{{"exit_code", status.exit_code}, {"wall_s", status.wall_s}}.dump(2) << '\n';
}

std::optional<RunStatus> read_status(const fs::path& dir) {
  std::ifstream in(dir / "status.json");
  if (!in) return std::nullopt;
  try {
    const auto j = nlohmann::json::parse(in);
    RunStatus s;
    s.exit_code = j.value("exit_code", 0);
    s.wall_s = j.value("wall_s", 0.0);
    return s;
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;  // a torn file: treat as not run
  }
}

bool run_done(const fs::path& dir, bool retry_failed) {
  if (fs::exists(dir / "summary.json")) return true;
  const auto st = read_status(dir);
  return st && st->exit_code != 0 && !retry_failed;
}

RunFolder read_run_folder(const fs::path& dir) {
  RunFolder f;
  f.status = read_status(dir);
  const bool has_summary = fs::exists(dir / "summary.json");
  f.present = has_summary || f.status.has_value();
  if (!f.present) return f;
  if (f.status && f.status->exit_code != 0) {
    f.problems.push_back(f.status->exit_code < 0
                             ? fmt::format("killed by signal {}", -f.status->exit_code)
                             : fmt::format("exit code {}", f.status->exit_code));
  }
  if (!has_summary) {
    f.problems.emplace_back("no summary.json");
    return f;
  }
  std::ifstream in(dir / "summary.json");
  try {
    f.summary = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    f.problems.emplace_back("unreadable summary.json");
  }
  return f;
}

RunResult read_run(const fs::path& dir, const RunSpec& spec, double min_coverage) {
  RunResult r;
  r.spec = spec;
  const RunFolder folder = read_run_folder(dir);
  r.present = folder.present;
  auto fail = [&r](std::string why) {
    r.failed = true;
    r.reason = r.reason.empty() ? std::move(why) : r.reason + "; " + why;
  };
  if (!r.present) {
    fail("not run");
    return r;
  }
  for (const auto& p : folder.problems) fail(p);
  if (!folder.summary) return r;
  const nlohmann::json& j = *folder.summary;
  r.frames = j.value("frames", 0);
  r.poses = j.value("poses", 0);
  r.duration_s = j.value("duration_s", 0.0);
  r.processing_s = j.value("processing_s", 0.0);
  r.rtf = j.value("realtime_factor", 0.0);
  r.reinitialisations = j.value("reinitialisations", 0);
  if (j.contains("ate_rmse_m")) r.rmse_m = j["ate_rmse_m"].get<double>();
  if (j.contains("ate_std_m")) r.sd_m = j["ate_std_m"].get<double>();
  if (j.contains("gt_path_length_m")) r.path_length_m = j["gt_path_length_m"].get<double>();
  if (r.reinitialisations > 0) fail(fmt::format("re-initialised {}x", r.reinitialisations));
  if (!r.rmse_m) fail("no ATE");
  if (j.contains("coverage")) r.coverage = j["coverage"].get<double>();
  // The time the poses cover (summary.json coverage) since the frame rate follows the image
  // motion; poses per frame for summaries written before it had that key.
  if (r.rmse_m && r.coverage && *r.coverage < min_coverage) {
    fail(fmt::format("poses on {:.0f} % of the time", 100.0 * *r.coverage));
  } else if (r.rmse_m && !r.coverage && r.frames > 0 && r.poses < min_coverage * r.frames) {
    fail(fmt::format("poses on {:.0f} % of frames", 100.0 * r.poses / r.frames));
  }
  return r;
}

int Csv::column(const std::string& name) const {
  const auto it = std::find(header.begin(), header.end(), name);
  return it == header.end() ? -1 : static_cast<int>(it - header.begin());
}

std::vector<double> Csv::numbers(const std::string& name) const {
  std::vector<double> out;
  const int c = column(name);
  if (c < 0) return out;
  out.reserve(rows.size());
  for (const auto& row : rows) {
    double v = std::numeric_limits<double>::quiet_NaN();
    if (static_cast<std::size_t>(c) < row.size()) {
      try {
        std::size_t used = 0;
        v = std::stod(row[c], &used);
        if (used != row[c].size()) v = std::numeric_limits<double>::quiet_NaN();
      } catch (const std::exception&) {
      }
    }
    out.push_back(v);
  }
  return out;
}

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::stringstream ss(line);
  while (std::getline(ss, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

Csv read_csv(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("cannot read '{}'", path.string()));
  Csv csv;
  std::string line;
  if (!std::getline(in, line)) return csv;
  csv.header = split_csv_line(line);
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty()) csv.rows.push_back(split_csv_line(line));
  }
  return csv;
}

namespace {

const RunResult* find(const std::vector<RunResult>& results, const std::string& scenario,
                      const std::string& config, bool imu) {
  for (const auto& r : results) {
    if (r.spec.scenario == scenario && r.spec.config == config && r.spec.imu == imu &&
        r.spec.serial) {
      return &r;
    }
  }
  return nullptr;
}

/// The table cell's short form of a failure reason ("re-initialised 3x" -> "R3",
/// "poses on 4 % of frames" or "... of the time" -> "4 % posed").
std::string short_reason(std::string reason) {
  auto replace = [&reason](const std::string& from, const std::string& to) {
    for (auto p = reason.find(from); p != std::string::npos; p = reason.find(from, p + to.size()))
      reason.replace(p, from.size(), to);
  };
  replace("re-initialised ", "R");
  replace("x;", ";");
  if (reason.size() > 1 && reason.back() == 'x' && reason[reason.size() - 2] >= '0' &&
      reason[reason.size() - 2] <= '9')
    reason.pop_back();
  replace("poses on ", "");
  replace(" of frames", " posed");
  replace(" of the time", " posed");
  return reason;
}

}  // namespace

std::string markdown_table(const std::vector<std::string>& header,
                           const std::vector<std::vector<std::string>>& rows) {
  std::string out = "|";
  for (const auto& h : header) out += " " + h + " |";
  out += "\n|";
  for (std::size_t i = 0; i < header.size(); ++i) out += i == 0 ? "---|" : "---:|";
  out += "\n";
  for (const auto& row : rows) {
    out += "|";
    for (const auto& c : row) out += " " + c + " |";
    out += "\n";
  }
  return out;
}

std::string ablation_markdown(const std::vector<RunResult>& results,
                              const std::vector<std::string>& scenarios,
                              const std::vector<SuiteConfig>& configs, bool imu) {
  std::vector<std::string> header{"Scenario"};
  for (const auto& c : configs) header.push_back(c.name);
  std::vector<std::vector<std::string>> rows;
  std::vector<int> failures(configs.size(), 0);
  std::vector<double> sum(configs.size(), 0.0);
  std::vector<int> n(configs.size(), 0);
  for (const auto& s : scenarios) {
    std::vector<std::string> row{s};
    double best = std::numeric_limits<double>::infinity();
    for (const auto& c : configs) {
      const RunResult* r = find(results, s, c.name, imu);
      if (r && !r->failed) best = std::min(best, *r->rmse_m);
    }
    for (std::size_t i = 0; i < configs.size(); ++i) {
      const RunResult* r = find(results, s, configs[i].name, imu);
      if (!r || !r->present) {
        row.emplace_back("–");
        continue;
      }
      if (r->failed) {
        ++failures[i];
        std::string cell = "✗ " + short_reason(r->reason);
        if (r->rmse_m) cell += fmt::format(" ({:.3f} / {:.3f})", *r->rmse_m, r->sd_m.value_or(0));
        row.push_back(cell);
        continue;
      }
      sum[i] += *r->rmse_m;
      ++n[i];
      std::string cell = fmt::format("{:.3f} / {:.3f}", *r->rmse_m, r->sd_m.value_or(0));
      if (*r->rmse_m == best) cell = "**" + cell + "**";
      row.push_back(cell);
    }
    rows.push_back(row);
  }
  std::vector<std::string> mean_row{"mean RMSE (successes)"}, fail_row{"failures"};
  for (std::size_t i = 0; i < configs.size(); ++i) {
    mean_row.push_back(n[i] > 0 ? fmt::format("{:.3f} (n={})", sum[i] / n[i], n[i]) : "–");
    fail_row.push_back(std::to_string(failures[i]));
  }
  rows.push_back(mean_row);
  rows.push_back(fail_row);
  return markdown_table(header, rows);
}

std::string ablation_csv(const std::vector<RunResult>& results) {
  std::string out =
      "scenario,config,imu,serial,status,reason,rmse_m,sd_m,reinitialisations,frames,poses,"
      "duration_s,processing_s,realtime_factor,path_length_m,coverage\n";
  auto opt = [](const std::optional<double>& v) {
    return v ? fmt::format("{:.6f}", *v) : std::string();
  };
  for (const auto& r : results) {
    std::string reason = r.reason;
    std::replace(reason.begin(), reason.end(), ',', ';');
    const std::string coverage =
        r.coverage
            ? fmt::format("{:.3f}", *r.coverage)
            : (r.frames > 0 ? fmt::format("{:.3f}", static_cast<double>(r.poses) / r.frames) : "");
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{:.3f},{:.3f},{:.4f},{},{}\n",
                       r.spec.scenario, r.spec.config, r.spec.imu ? 1 : 0, r.spec.serial ? 1 : 0,
                       !r.present ? "missing" : (r.failed ? "failed" : "ok"), reason, opt(r.rmse_m),
                       opt(r.sd_m), r.reinitialisations, r.frames, r.poses, r.duration_s,
                       r.processing_s, r.rtf, opt(r.path_length_m), coverage);
  }
  return out;
}

TimingRow average_column(const std::vector<fs::path>& diagnostics, const std::string& module,
                         const std::string& column, bool only_positive, const std::string& source) {
  TimingRow row;
  row.module = module;
  row.source = source;
  double sum = 0.0;
  for (const auto& path : diagnostics) {
    if (!fs::exists(path)) continue;
    const Csv csv = read_csv(path);
    const auto v = csv.numbers(column);
    const auto tracked = csv.numbers("tracked");
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i])) continue;
      if (only_positive ? v[i] <= 0.0 : (i >= tracked.size() || tracked[i] != 1.0)) continue;
      sum += v[i];
      ++row.samples;
    }
  }
  row.mean_ms = row.samples > 0 ? sum / row.samples : std::numeric_limits<double>::quiet_NaN();
  return row;
}

std::string timing_markdown(const std::vector<TimingRow>& rows) {
  std::vector<std::vector<std::string>> cells;
  for (const auto& r : rows) {
    cells.push_back({r.module, r.samples > 0 ? fmt::format("{:.3f}", r.mean_ms) : "–",
                     std::to_string(r.samples), r.source});
  }
  return markdown_table({"Module", "mean [ms]", "samples", "measured on"}, cells);
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

namespace {

std::string inline_html(const std::string& text) {
  std::string s = html_escape(text);
  std::string out;
  bool open = false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.compare(i, 2, "**") == 0) {
      out += open ? "</b>" : "<b>";
      open = !open;
      ++i;
    } else if (s[i] == '`') {
      out += "<code>";
      const auto end = s.find('`', i + 1);
      out += s.substr(i + 1, end == std::string::npos ? std::string::npos : end - i - 1);
      out += "</code>";
      if (end == std::string::npos) break;
      i = end;
    } else {
      out += s[i];
    }
  }
  if (open) out += "</b>";
  return out;
}

std::vector<std::string> table_cells(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::stringstream ss(line.substr(1));
  while (std::getline(ss, cell, '|')) {
    cell.erase(0, cell.find_first_not_of(' '));
    cell.erase(cell.find_last_not_of(' ') + 1);
    cells.push_back(cell);
  }
  if (!cells.empty() && cells.back().empty() && line.back() == '|') cells.pop_back();
  return cells;
}

}  // namespace

std::string markdown_to_html(const std::string& markdown) {
  std::string out;
  std::stringstream in(markdown);
  std::string line;
  bool in_table = false, header_done = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line.front() == '|') {
      const auto cells = table_cells(line);
      if (!in_table) {
        out += "<table>\n";
        in_table = true;
        header_done = false;
        out += "<tr>";
        for (const auto& c : cells) out += "<th>" + inline_html(c) + "</th>";
        out += "</tr>\n";
        continue;
      }
      if (!header_done && line.find("---") != std::string::npos) {
        header_done = true;
        continue;
      }
      out += "<tr>";
      for (const auto& c : cells) out += "<td>" + inline_html(c) + "</td>";
      out += "</tr>\n";
      continue;
    }
    if (in_table) {
      out += "</table>\n";
      in_table = false;
    }
    if (line.rfind("## ", 0) == 0) {
      out += "<h2>" + inline_html(line.substr(3)) + "</h2>\n";
    } else if (line.rfind("# ", 0) == 0) {
      out += "<h1>" + inline_html(line.substr(2)) + "</h1>\n";
    } else if (!line.empty()) {
      out += "<p>" + inline_html(line) + "</p>\n";
    }
  }
  if (in_table) out += "</table>\n";
  return out;
}

std::string base64(const std::string& bytes) {
  static constexpr char kTable[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const auto a = static_cast<unsigned char>(bytes[i]);
    const auto b = static_cast<unsigned char>(bytes[i + 1]);
    const auto c = static_cast<unsigned char>(bytes[i + 2]);
    out += kTable[a >> 2];
    out += kTable[((a & 3) << 4) | (b >> 4)];
    out += kTable[((b & 15) << 2) | (c >> 6)];
    out += kTable[c & 63];
  }
  const std::size_t rest = bytes.size() - i;
  if (rest == 1) {
    const auto a = static_cast<unsigned char>(bytes[i]);
    out += kTable[a >> 2];
    out += kTable[(a & 3) << 4];
    out += "==";
  } else if (rest == 2) {
    const auto a = static_cast<unsigned char>(bytes[i]);
    const auto b = static_cast<unsigned char>(bytes[i + 1]);
    out += kTable[a >> 2];
    out += kTable[((a & 3) << 4) | (b >> 4)];
    out += kTable[(b & 15) << 2];
    out += '=';
  }
  return out;
}

}  // namespace aquaev::suite
