#!/usr/bin/env bash
# Command 1 of the README: install dependencies, build, simulate a short underwater sequence
# (the `smoke` scenario), run SLAM on it and evaluate the trajectory against the ground truth.
#   OUT=/some/dir bash scripts/quickstart.sh     (default OUT: build/quickstart)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh release aquaev  # only the program it runs (not the tests)
aquaev=build/release/apps/aquaev
out="${OUT:-build/quickstart}"
mkdir -p "$out"
echo "== simulating the smoke scenario into $out/sim"
"$aquaev" simulate --scenario smoke --out "$out/sim"
echo "== running SLAM (stereo events + IMU)"
"$aquaev" run --input "$out/sim/data.bag" --calib "$out/sim/calibration" --gt "$out/sim/gt.tum" \
  --out "$out/run"
echo "== evaluating (evo-compatible ATE, SE(3) alignment)"
"$aquaev" eval --gt "$out/sim/gt.tum" --est "$out/run/trajectory.tum" --align se3 \
  --plot "$out/run/trajectory.png"
echo
echo "outputs:"
echo "  simulated data   $out/sim  (data.bag, gt.tum, calibration/, info.json)"
echo "  SLAM run         $out/run  (trajectory.tum, diagnostics.csv, map.ply, summary.json)"
echo "  trajectory plot  $out/run/trajectory.png"
