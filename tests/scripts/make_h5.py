#!/usr/bin/python3
"""Writes small HDF5 event files in the DSEC, TUM-VIE and MVSEC layouts (tests only).

usage: make_h5.py LAYOUT OUT N [blosc]
  dsec    events/{x,y,t,p} (uint16, uint16, uint32 us after t_offset, uint8), t_offset, ms_to_idx
  tumvie  events/{x,y,t,p} with int64 t [us], ms_to_idx
  mvsec   davis/left/events and davis/right/events, N x 4 float64 (x, y, t [s], p = -1/+1)
Event i: x = i % 640, y = (7 * i) % 480, t = 1000 + 37 * i us, p = i % 3 == 0.
With "blosc" the DSEC datasets use the Blosc filter (32001) like the real DSEC files; prints
"blosc unavailable" and exits 3 when the filter cannot be used. Exit 3 also when h5py is absent.
"""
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
        elif layout == "mvsec":
            for side, shift in (("left", 0), ("right", 5)):
                ev = np.stack([x.astype(np.float64) + shift, y.astype(np.float64),
                               1.5e9 + t_us * 1e-6, np.where(p > 0, 1.0, -1.0)], axis=1)
                f.create_dataset("davis/%s/events" % side, data=ev)
        else:
            raise SystemExit("unknown layout %s" % layout)


if __name__ == "__main__":
    main()
