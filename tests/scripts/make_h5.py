#!/usr/bin/python3
"""Writes small HDF5 event files in the DSEC, TUM-VIE and MVSEC layouts (tests only).

usage: make_h5.py LAYOUT OUT N [blosc]
  dsec    events/{x,y,t,p} (uint16, uint16, uint32 us after t_offset, uint8), t_offset, ms_to_idx;
          and rectify_map.h5 (480 x 640 x 2 float32) beside OUT, as DSEC ships it
  tumvie  events/{x,y,t,p} with int64 t [us], ms_to_idx
  mvsec   davis/left/events and davis/right/events, N x 4 float64 (x, y, t [s], p = -1/+1);
          davis/left/image_raw (2 x 260 x 346 uint8) with image_raw_ts; davis/left/imu (K x 6:
          ax ay az wx wy wz) with imu_ts at 1 kHz over the events' span: sample k at
          t = 1.5e9 + 0.001 + 0.001 k s, acc (0.001 k, 0, 9.81), gyro (0, 0, 0.01);
          when OUT ends in _data.hdf5, ground truth in the sibling _gt.hdf5: davis/left/pose
          (M x 4 x 4) with pose_ts at 100 Hz, pose m at t = 1.5e9 + 0.002 + 0.01 m s,
          translation (0.01 m, 0, 0), rotation 0.001 m rad about z; davis/left/odometry likewise
          with translation (0, 0.01 m, 0)
Event i: x = i % 640, y = (7 * i) % 480, t = 1000 + 37 * i us, p = i % 3 == 0.
With "blosc" the DSEC datasets use the Blosc filter (32001) like the real DSEC files; prints
"blosc unavailable" and exits 3 when the filter cannot be used. Exit 3 also when h5py is absent.
"""
import os
import sys

try:
    import h5py
    import numpy as np
except ImportError as e:
    print("h5py unavailable: %s" % e)
    sys.exit(3)


def main():
    layout, out, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
    blosc = len(sys.argv) > 4 and sys.argv[4] == "blosc"
    i = np.arange(n, dtype=np.int64)
    x, y = (i % 640).astype(np.uint16), ((7 * i) % 480).astype(np.uint16)
    t_us = 1000 + 37 * i
    p = (i % 3 == 0).astype(np.uint8)
    kw = {}
    if blosc:
        # (reserved x4, clevel 5, shuffle 1, compressor 1 = lz4)
        kw = dict(compression=32001, compression_opts=(0, 0, 0, 0, 5, 1, 1), chunks=(4096,))
    with h5py.File(out, "w") as f:
        if layout in ("dsec", "tumvie"):
            g = f.create_group("events")
            try:
                g.create_dataset("x", data=x, **kw)
            except (ValueError, OSError) as e:
                print("blosc unavailable: %s" % e)
                sys.exit(3)
            g.create_dataset("y", data=y, **kw)
            g.create_dataset("p", data=p, **kw)
            if layout == "dsec":
                g.create_dataset("t", data=t_us.astype(np.uint32), **kw)
                f.create_dataset("t_offset", data=np.int64(1_600_000_000_000_000))
            else:
                g.create_dataset("t", data=t_us.astype(np.int64), **kw)
            ms = np.searchsorted(t_us, np.arange(0, t_us[-1] // 1000 + 1) * 1000)
            f.create_dataset("ms_to_idx", data=ms.astype(np.uint64))
            if layout == "dsec":
                rect = os.path.join(os.path.dirname(os.path.abspath(out)), "rectify_map.h5")
                with h5py.File(rect, "w") as r:
                    r.create_dataset("rectify_map", data=np.zeros((480, 640, 2), np.float32))
        elif layout == "mvsec":
            for side, shift in (("left", 0), ("right", 5)):
                ev = np.stack([x.astype(np.float64) + shift, y.astype(np.float64),
                               1.5e9 + t_us * 1e-6, np.where(p > 0, 1.0, -1.0)], axis=1)
                f.create_dataset("davis/%s/events" % side, data=ev)
            f.create_dataset("davis/left/image_raw", data=np.zeros((2, 260, 346), np.uint8))
            f.create_dataset("davis/left/image_raw_ts", data=np.array([1.5e9, 1.5e9 + 0.05]))
            k = np.arange(int(t_us[-1] // 1000), dtype=np.float64)
            imu = np.zeros((k.size, 6))
            imu[:, 0], imu[:, 2], imu[:, 5] = 0.001 * k, 9.81, 0.01
            f.create_dataset("davis/left/imu", data=imu)
            f.create_dataset("davis/left/imu_ts", data=1.5e9 + 0.001 + 0.001 * k)
            if out.endswith("_data.hdf5"):
                with h5py.File(out[: -len("_data.hdf5")] + "_gt.hdf5", "w") as g:
                    m = np.arange(int(t_us[-1] // 10000), dtype=np.float64)
                    for name, axis in (("pose", 0), ("odometry", 1)):
                        T = np.tile(np.eye(4), (m.size, 1, 1))
                        c, s = np.cos(0.001 * m), np.sin(0.001 * m)
                        T[:, 0, 0], T[:, 0, 1], T[:, 1, 0], T[:, 1, 1] = c, -s, s, c
                        T[:, axis, 3] = 0.01 * m
                        g.create_dataset("davis/left/" + name, data=T)
                        g.create_dataset("davis/left/%s_ts" % name, data=1.5e9 + 0.002 + 0.01 * m)
        else:
            raise SystemExit("unknown layout %s" % layout)


if __name__ == "__main__":
    main()
