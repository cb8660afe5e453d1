#!/usr/bin/python3
"""RSS curve of `aquaev bench soak` (DIR/soak.csv) as a PNG.

    /usr/bin/python3 scripts/plot_soak.py DIR/soak.csv [docs/img/performance_soak_rss.png]

Needs Debian's matplotlib (/usr/bin/python3). Marks the RSS after the first minute and the
+-5 % band of issue #16's check around it.
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    src = sys.argv[1]
    out = sys.argv[2] if len(sys.argv) > 2 else "docs/img/performance_soak_rss.png"
    t, rss = [], []
    with open(src, newline="") as f:
        for row in csv.DictReader(f):
            t.append(float(row["data_s"]) / 60.0)
            rss.append(float(row["rss_mb"]))
    if not t:
        sys.exit(f"{src}: no rows")
    ref = next((r for m, r in zip(t, rss) if m >= 1.0 - 1e-9), None)
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(t, rss, "-", color="tab:blue", lw=1.5, label="RSS")
    if ref is not None:
        ax.axhline(ref, color="0.4", lw=0.8, ls="--", label=f"after 1 min: {ref:.1f} MB")
        ax.axhspan(ref * 0.95, ref * 1.05, color="tab:green", alpha=0.12, label="±5 %")
        ax.set_title(f"bench soak: RSS at the end {rss[-1]:.1f} MB, {rss[-1] / ref:.3f} × 1 min")
    ax.set_xlabel("data [min]")
    ax.set_ylabel("resident set [MB]")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
