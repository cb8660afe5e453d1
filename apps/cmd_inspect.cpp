/// `aquaev inspect INPUT [--json]`: what a recording holds (topics, types, counts, rates, time
/// span, sensor size, decoded event counts) — the first thing to run on a new recording.

#include <iostream>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "aquaev/core/time.hpp"
#include "aquaev/io/event_source.hpp"
#include "aquaev/io/inspect.hpp"

#include "commands.hpp"

namespace aquaev::app {

namespace {

/// 1234567 -> "1,234,567".
std::string grouped(std::uint64_t v) {
  const std::string digits = std::to_string(v);
  std::string s;
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) s.push_back(',');
    s.push_back(digits[i]);
  }
  return s;
}

/// A stamp as seconds with all nine digits (never through a double).
std::string stamp(TimeNs t) {
  const char* sign = t < 0 ? "-" : "";
  const TimeNs a = t < 0 ? -t : t;
  return fmt::format("{}{}.{:09d}", sign, a / kNsPerSecond, a % kNsPerSecond);
}

nlohmann::json to_json(const io::InputSummary& s) {
  nlohmann::json j;
  j["path"] = s.path;
  j["format"] = s.format;
  if (!s.storage.empty()) j["storage"] = s.storage;
  j["file_bytes"] = s.file_bytes;
  j["messages"] = s.messages;
  j["t_begin_ns"] = s.t_begin_ns;
  j["t_end_ns"] = s.t_end_ns;
  j["t_begin"] = stamp(s.t_begin_ns);
  j["t_end"] = stamp(s.t_end_ns);
  j["duration_s"] = to_seconds(s.t_end_ns - s.t_begin_ns);
  j["notes"] = s.notes;
  j["topics"] = nlohmann::json::array();
  for (const auto& t : s.topics) {
    nlohmann::json o;
    o["name"] = t.name;
    o["type"] = t.type;
    o["md5"] = t.md5;
    o["messages"] = t.messages;
    o["rate_hz"] = t.rate_hz;
    o["t_first_ns"] = t.t_first_ns;
    o["t_last_ns"] = t.t_last_ns;
    o["decoded"] = t.decoded;
    o["triggers"] = t.triggers;
    if (t.is_events) {
      o["encoding"] = t.encoding;
      o["width"] = t.width;
      o["height"] = t.height;
      o["events"] = t.events;
      o["on"] = t.on;
      o["off"] = t.off;
      o["out_of_bounds"] = t.out_of_bounds;
      o["out_of_order"] = t.out_of_order;
      o["empty_messages"] = t.empty_messages;
      o["t_event_first_ns"] = t.t_event_first_ns;
      o["t_event_last_ns"] = t.t_event_last_ns;
    }
    j["topics"].push_back(o);
  }
  const io::RecoveryReport& r = s.recovery;
  j["recovery"] = {{"clean", r.clean()},
                   {"scanned", r.scanned},
                   {"truncated", r.truncated},
                   {"damaged_chunks", r.damaged_chunks},
                   {"skipped_bytes", r.skipped_bytes},
                   {"lost_messages", r.lost_messages},
                   {"recovered_messages", r.recovered_messages},
                   {"notes", r.notes}};
  return j;
}

void print_text(const io::InputSummary& s) {
  std::cout << fmt::format("input:     {} ({}{}, {} bytes)\n", s.path, s.format,
                           s.storage.empty() ? "" : " " + s.storage, grouped(s.file_bytes));
  std::cout << fmt::format("time span: {} .. {} ({:.3f} s)\n", stamp(s.t_begin_ns),
                           stamp(s.t_end_ns), to_seconds(s.t_end_ns - s.t_begin_ns));
  std::cout << fmt::format("messages:  {}\n\n", grouped(s.messages));
  std::cout << fmt::format("{:<32} {:<34} {:>10} {:>10}\n", "topic", "type", "messages",
                           "rate [Hz]");
  for (const auto& t : s.topics) {
    std::cout << fmt::format("{:<32} {:<34} {:>10} {:>10.1f}{}\n", t.name, t.type,
                             grouped(t.messages), t.rate_hz, t.decoded ? "" : "  (not decoded)");
    if (t.is_events) {
      std::cout << fmt::format("    events {} (ON {}, OFF {}), sensor {}x{}{}\n", grouped(t.events),
                               grouped(t.on), grouped(t.off), t.width, t.height,
                               t.encoding.empty() ? "" : ", encoding " + t.encoding);
      std::cout << fmt::format(
          "    event times {} .. {}; out of bounds {}, out of order {}, "
          "empty messages {}{}\n",
          stamp(t.t_event_first_ns), stamp(t.t_event_last_ns), grouped(t.out_of_bounds),
          grouped(t.out_of_order), grouped(t.empty_messages),
          t.triggers ? ", trigger words " + grouped(t.triggers) : "");
    } else if (t.triggers > 0) {
      std::cout << fmt::format("    triggers {}\n", grouped(t.triggers));
    }
  }
  const io::RecoveryReport& r = s.recovery;
  if (!r.clean()) {
    std::cout << fmt::format(
        "\nrecovery:  {}{}{} damaged chunks skipped, {} bytes not read, {} messages known lost, {} "
        "messages recovered from a cut-off chunk\n",
        r.scanned ? "found by a linear scan; " : "", r.truncated ? "the file is cut off; " : "",
        grouped(r.damaged_chunks), grouped(r.skipped_bytes), grouped(r.lost_messages),
        grouped(r.recovered_messages));
    for (const auto& n : r.notes) std::cout << "    " << n << '\n';
  }
  for (const auto& n : s.notes) std::cout << "note: " << n << '\n';
}

}  // namespace

void add_inspect_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "inspect",
      "Summarise a recording (ROS1 bag, rosbag2 folder or .mcap / .db3 file, Event Camera Dataset "
      "folder, HDF5, Prophesee RAW or AEDAT4 file): topics (streams), types, message counts, "
      "rates, time span, sensor size, decoded event counts (total, ON, OFF) and what was damaged "
      "or cut off and recovered.");
  auto input = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  auto format = std::make_shared<std::string>("auto");
  cmd->add_option(
         "input", *input,
         "Bag file, rosbag2 folder or file, ECD folder, HDF5, Prophesee RAW or AEDAT4 file")
      ->required();
  cmd->add_flag("--json", *json, "Print JSON instead of text");
  cmd->add_option("--format", *format, "Input format (default: by content)")
      ->check(CLI::IsMember(io::input_formats()));
  cmd->callback([input, json, format] {
    const io::InputSummary s = io::inspect_input(*input, *format);
    for (const auto& n : s.recovery.notes) std::cerr << "aquaev: warning: " << n << '\n';
    if (*json) {
      std::cout << to_json(s).dump(2) << '\n';
    } else {
      print_text(s);
    }
  });
}

}  // namespace aquaev::app
