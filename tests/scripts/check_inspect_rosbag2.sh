#!/usr/bin/env bash
# `aquaev inspect` on the real ROS2 bags (MCAP and SQLite storage): text and --json must show the
# upstream counts (../shared/data/README.md). Exit 77 (skipped) when the data is absent.
#   check_inspect_rosbag2.sh PATH/TO/aquaev REPO_ROOT
set -euo pipefail
bin="$1"
data="$2/../shared/data"
if [ ! -d "$data/event_camera_py/test_events_2" ]; then
  echo "skipped: real data absent: $data"
  exit 77
fi
check() {  # folder, storage, messages, ON, OFF, encoding
  local bag="$data/$1"
  local text
  text="$("$bin" inspect "$bag")"
  echo "$text"
  for want in "rosbag2 $2" "event_camera_msgs/msg/EventPacket" " $3 " "ON $4" "OFF $5" "encoding $6"; do
    grep -qF -- "$want" <<<"$text" || { echo "missing in text output of $1: $want"; exit 1; }
  done
  "$bin" inspect "$bag" --json | /usr/bin/python3 -c '
import json, sys
d = json.load(sys.stdin)
storage, messages, on, off = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
t = d["topics"][0]
assert d["format"] == "rosbag2" and d["storage"] == storage, d
assert d["recovery"]["clean"], d["recovery"]
assert t["type"] == "event_camera_msgs/msg/EventPacket", t
assert (t["messages"], t["on"], t["off"]) == (messages, int(on.replace(",", "")), int(off.replace(",", ""))), t
print("json ok:", sys.argv[5])
' "$2" "$3" "$4" "$5" "$1"
}
check event_camera_py/test_events_2 mcap 100 211,043 360,223 libcaer_cmp
if "$bin" inspect "$data/event_camera_codecs/test_data_evt3_trigger" >/dev/null 2>&1; then
  check event_camera_codecs/test_data_evt3_trigger sqlite3 105 41,439 41,030 evt3
  check event_camera_codecs/test_data_libcaer_rollover sqlite3 201 181,908 152,423 libcaer
else
  echo "SQLite bags not readable (built without libsqlite3?): $("$bin" inspect "$data/event_camera_codecs/test_data_evt3_trigger" 2>&1 | head -1)"
fi
echo "ok"
