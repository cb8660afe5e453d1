#!/usr/bin/env bash
# `aquaev inspect` on the real Prophesee bag: text and --json must show the topic, its type,
# 517 messages and 218,291 OFF / 125,183 ON events. Exit 77 (skipped) when the data is absent.
#   check_inspect.sh PATH/TO/aquaev REPO_ROOT
set -euo pipefail
bin="$1"
bag="$2/../shared/data/event_camera_py/test_events_1.bag"
if [ ! -f "$bag" ]; then
  echo "skipped: real data absent: $bag"
  exit 77
fi
text="$("$bin" inspect "$bag")"
echo "$text"
for want in "/event_camera/events" "event_camera_msgs/EventPacket" " 517 " "ON 125,183" "OFF 218,291" "time span:"; do
  grep -qF -- "$want" <<<"$text" || { echo "missing in text output: $want"; exit 1; }
done
json="$("$bin" inspect "$bag" --json)"
/usr/bin/python3 - "$json" <<'PY'
import json, sys
d = json.loads(sys.argv[1])
t = d["topics"][0]
assert t["name"] == "/event_camera/events", t
assert t["type"] == "event_camera_msgs/EventPacket", t
assert (t["messages"], t["events"], t["on"], t["off"]) == (517, 343474, 125183, 218291), t
assert abs(d["duration_s"] - 2.076) < 0.01, d["duration_s"]
print("json ok")
PY
# bad input: exit code 2 and a one-line message
if "$bin" inspect /nonexistent.bag 2>/dev/null; then echo "expected failure"; exit 1; fi
rc=0; "$bin" inspect /nonexistent.bag 2>/dev/null || rc=$?
[ "$rc" -eq 2 ] || { echo "exit code $rc, want 2"; exit 1; }
echo "ok"
