#!/usr/bin/env bash
# The event-camera files from the command line (issue #15): `aquaev inspect` (text and --json),
# `aquaev tau-curve` and `aquaev run --no-imu` on the real AEDAT4 recording and on a Prophesee
# RAW file made from the real EVT 3.0 bag (its EventPacket payloads are the camera's word stream),
# a stereo pair of files (--input-right), and --left-topic on a monocular bag.
# Exit 77 (skipped) when the data is absent.
#   check_files_cli.sh PATH/TO/aquaev REPO_ROOT
set -euo pipefail
bin="$1"
root="$2"
data="$root/../shared/data"
aedat="$data/aestream/davis.aedat4"
bag="$data/event_camera_py/test_events_1.bag"
if [ ! -f "$aedat" ] || [ ! -f "$bag" ]; then
  echo "skipped: real data absent: $aedat or $bag"
  exit 77
fi
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
py=/usr/bin/python3

# ---- AEDAT4 ----
text="$("$bin" inspect "$aedat")"
echo "$text"
for want in "aedat4/EVTS" "events 117,667" "sensor 346x260" "aedat4/IMUS" " 130 " "triggers 15"; do
  grep -qF -- "$want" <<<"$text" || { echo "missing in text output: $want"; exit 1; }
done
"$bin" inspect "$aedat" --json >"$tmp/a.json"
$py - "$tmp/a.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
t = {x["type"]: x for x in d["topics"]}
assert d["format"] == "aedat4", d["format"]
assert t["aedat4/EVTS"]["events"] == 117667, t["aedat4/EVTS"]
assert (t["aedat4/EVTS"]["width"], t["aedat4/EVTS"]["height"]) == (346, 260)
assert t["aedat4/IMUS"]["messages"] == 130, t["aedat4/IMUS"]
assert t["aedat4/TRIG"]["triggers"] == 15, t["aedat4/TRIG"]
assert t["aedat4/FRME"]["messages"] == 3, t["aedat4/FRME"]
print("aedat4 json ok")
PY
"$bin" tau-curve -i "$aedat" --at 0.05,0.1 -o "$tmp/tau_a" --count 8 --images 0 | tail -1
[ -s "$tmp/tau_a/tau_curve.csv" ] || { echo "no tau_curve.csv"; exit 1; }
"$bin" run -i "$aedat" --calib "$root/tests/data/calib/davis346_stereo" --no-imu -o "$tmp/run_a" -q | tee "$tmp/run_a.txt"
grep -q "^frames [1-9]" "$tmp/run_a.txt" || { echo "run on AEDAT4: no frames"; exit 1; }

# ---- Prophesee RAW (EVT 3.0) from the real bag ----
$py - "$bag" "$tmp/real.raw" <<'PY'
import struct, sys, rosbag
with open(sys.argv[2], "wb") as f:
    f.write(b"% evt 3.0\n% format EVT3;height=480;width=640\n% end\n")
    for _, msg, _ in rosbag.Bag(sys.argv[1]).read_messages(raw=True):
        b = msg[1]
        p = 12 + 4 + struct.unpack_from("<I", b, 12)[0]     # header: seq, stamp, frame_id
        p += 24                                             # height, width, seq, time_base
        n = struct.unpack_from("<I", b, p)[0]
        assert b[p + 4:p + 4 + n] == b"evt3"
        p += 4 + n + 1                                      # encoding, is_bigendian
        n = struct.unpack_from("<I", b, p)[0]
        f.write(b[p + 4:p + 4 + n])
PY
text="$("$bin" inspect "$tmp/real.raw")"
echo "$text"
for want in "prophesee/raw" "ON 125,183" "OFF 218,291" "sensor 640x480" "encoding evt3" "trigger words 4,157"; do
  grep -qF -- "$want" <<<"$text" || { echo "missing in text output: $want"; exit 1; }
done
"$bin" inspect "$tmp/real.raw" --json >"$tmp/r.json"
$py - "$tmp/r.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
t = d["topics"][0]
assert d["format"] == "raw", d["format"]
assert (t["events"], t["on"], t["off"], t["triggers"]) == (343474, 125183, 218291, 4157), t
assert abs(d["duration_s"] - 2.078) < 0.01, d["duration_s"]
print("raw json ok")
PY
# a stereo calibration of the right size for the 640x480 recording (made-up intrinsics)
mkdir -p "$tmp/calib640"
sed -e 's/resolution: \[346, 260\]/resolution: [640, 480]/' \
    -e 's/intrinsics: \[254.37, 254.12, 171.48, 127.93\]/intrinsics: [500.0, 500.0, 320.0, 240.0]/' \
    -e 's/intrinsics: \[252.91, 252.77, 175.06, 130.42\]/intrinsics: [500.0, 500.0, 320.0, 240.0]/' \
    "$root/tests/data/calib/davis346_stereo/camchain-imucam.yaml" >"$tmp/calib640/camchain-imucam.yaml"
"$bin" tau-curve -i "$tmp/real.raw" --at 0.5,1.5 -o "$tmp/tau_r" --count 8 --images 0 | tail -1
"$bin" run -i "$tmp/real.raw" --calib "$tmp/calib640/camchain-imucam.yaml" --no-imu --duration 1.0 -o "$tmp/run_r" -q | tee "$tmp/run_r.txt"
grep -q "^frames [1-9]" "$tmp/run_r.txt" || { echo "run on RAW: no frames"; exit 1; }
# the same file as the right camera, 1 ms later: a stereo recording from two files
"$bin" run -i "$tmp/real.raw" --input-right "$tmp/real.raw" --right-offset-ns 1000000 \
  --calib "$tmp/calib640/camchain-imucam.yaml" --no-imu --duration 0.5 -o "$tmp/run_s" -q
$py - "$tmp/run_s/diagnostics.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
right = sum(int(r["events_right"]) for r in rows)
assert rows and right > 0, ("no right events", len(rows))
print(f"stereo pair ok: {len(rows)} frames, {right} right events")
PY

# ---- --left-topic on a monocular bag (no YAML needed) ----
"$bin" tau-curve -i "$bag" --left-topic /event_camera/events --at 1.0 -o "$tmp/tau_b" --count 8 --images 0 | tail -1

# ---- bad input: exit code 2 and a one-line message ----
printf '%% evt 9.0\n%% end\n' >"$tmp/bad.raw"
rc=0; "$bin" inspect "$tmp/bad.raw" 2>"$tmp/err.txt" || rc=$?
[ "$rc" -eq 2 ] || { echo "exit code $rc, want 2"; exit 1; }
grep -q "evt '9.0' is not supported" "$tmp/err.txt" || { cat "$tmp/err.txt"; exit 1; }
echo "ok"
