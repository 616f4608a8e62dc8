#!/usr/bin/env python3
"""Figures and numbers of a coupled structural run (bpm-run results.h5, docs/results.md), the way
Sect. 3.3 of the paper reports its 1173 K run:

  structure-history.png    broken-bond fraction, mass ratio, core and surface temperature over time
  structure-snapshots.png  an axial slice (particles within one mean radius of the plane y = y_c)
                           at up to five snapshot times: temperature, char fraction X_C, and the
                           bonds broken so far (their midpoints at breakage)
  structure-stats.json     final broken-bond fraction, the times by which 10/50/90 % of the
                           breakages had happened, the share of breakages within 0.5 s after their
                           bond's char onset (X_C >= 0.1; the paper: about 85 %), the peak
                           core-surface temperature difference

Usage: structure-figures.py RESULTS.h5 OUTDIR   (needs h5py, numpy, matplotlib)
"""
import json
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main(path, outdir):
    os.makedirs(outdir, exist_ok=True)
    f = h5py.File(path, "r")
    h = {k: f["history"][k][()] for k in f["history"].keys()}
    nbonds = f["topology/bond_pair"].shape[0]
    pair = f["topology/bond_pair"][()]
    ev_t = f["events/broken_bonds/time"][()]
    ev_b = f["events/broken_bonds/bond"][()]
    ev_x = f["events/broken_bonds/position"][()]
    snaps = sorted(f["snapshots"].keys())
    last = f["snapshots"][snaps[-1]]
    t = h["time"]

    # History figure.
    fig, ax = plt.subplots(1, 3, figsize=(15, 4))
    ax[0].plot(t, h["broken_bonds"] / nbonds * 100, label="broken bonds [%]")
    if "largest_fragment_fraction" in h:
        ax[0].plot(t, (1 - h["largest_fragment_fraction"]) * 100, label="mass off the largest fragment [%]")
        ax[0].legend(fontsize=8)
    ax[0].set_xlabel("t [s]")
    ax[0].set_ylabel("%")
    ax[0].grid(alpha=0.3)
    ax[1].plot(t, h["mass_ratio"])
    ax[1].set_xlabel("t [s]")
    ax[1].set_ylabel("m / m0")
    ax[1].grid(alpha=0.3)
    ax[2].plot(t, h["core_temperature"], label="core")
    ax[2].plot(t, h["surface_temperature"], label="surface (mean)")
    ax[2].plot(t, h["surface_temperature"] - h["core_temperature"], label="surface - core")
    ax[2].set_xlabel("t [s]")
    ax[2].set_ylabel("T [K]")
    ax[2].legend()
    ax[2].grid(alpha=0.3)
    fig.suptitle(os.path.basename(path))
    fig.tight_layout()
    fig.savefig(os.path.join(outdir, "structure-history.png"), dpi=110)
    plt.close(fig)

    # Snapshot slices: up to five snapshots spread over the run.
    pick = sorted(set(np.linspace(0, len(snaps) - 1, min(5, len(snaps))).round().astype(int)))
    x0 = f["snapshots"][snaps[0]]["particles/position"][()]
    yc = 0.5 * (x0[:, 1].min() + x0[:, 1].max())
    zr = np.ptp(x0[:, 2]) * 1e3 + 0.5
    xr = np.ptp(x0[:, 0]) * 1e3 + 0.5
    # the initial pellet's box (+ 15 %): fragments that flew off would otherwise set the axes
    zlim = (x0[:, 2].min() * 1e3 - 0.15 * zr, x0[:, 2].max() * 1e3 + 0.15 * zr)
    xlim = (x0[:, 0].min() * 1e3 - 0.15 * xr, x0[:, 0].max() * 1e3 + 0.15 * xr)
    panel_w = 5.0 if zr > xr else 3.5
    panel_h = max(1.6, panel_w * xr / zr + 0.6)
    fig, ax = plt.subplots(len(pick), 3, figsize=(3 * panel_w, panel_h * len(pick)), squeeze=False)
    pt_per_mm = 0.75 * panel_w * 72 / zr  # marker size: the particle's diameter in points
    for row, i in enumerate(pick):
        s = f["snapshots"][snaps[i]]
        ts = float(s.attrs["time"]) if "time" in s.attrs else float(i)
        x = s["particles/position"][()]
        r = s["particles/radius"][()]
        slab = np.abs(x[:, 1] - yc) < r.mean()
        size = (2 * r[slab] * 1e3 * pt_per_mm) ** 2
        for col, (name, cmap, lo, hi) in enumerate(
            [("temperature", "inferno", 300, 1173), ("char_fraction", "viridis", 0, 1)]
        ):
            v = s["particles/" + name][()]
            im = ax[row, col].scatter(x[slab, 2] * 1e3, x[slab, 0] * 1e3, c=v[slab], s=size, cmap=cmap,
                                      vmin=lo, vmax=hi, linewidths=0)
            fig.colorbar(im, ax=ax[row, col], shrink=0.8)
            ax[row, col].set_title(f"{name}, t = {ts:.2f} s", fontsize=9)
        done = ev_t <= ts + 1e-12
        bslab = done & (np.abs(ev_x[:, 1] - yc) < r.mean())
        ax[row, 2].scatter(x[slab, 2] * 1e3, x[slab, 0] * 1e3, s=size, c="0.85", linewidths=0)
        ax[row, 2].scatter(ev_x[bslab, 2] * 1e3, ev_x[bslab, 0] * 1e3, s=1.5, c="crimson", linewidths=0)
        ax[row, 2].set_title(f"broken bonds {done.sum() / nbonds * 100:.1f} %, t = {ts:.2f} s", fontsize=9)
        for c in range(3):
            ax[row, c].set_xlim(*zlim)
            ax[row, c].set_ylim(*xlim)
            ax[row, c].set_aspect("equal")
            ax[row, c].set_xlabel("z [mm]", fontsize=8)
            ax[row, c].set_ylabel("x [mm]", fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(outdir, "structure-snapshots.png"), dpi=100)
    plt.close(fig)

    # Numbers.
    stats = {"results": path, "particles": int(x0.shape[0]), "bonds": int(nbonds),
             "end_time_s": float(t[-1]), "final_mass_ratio": float(h["mass_ratio"][-1]),
             "broken_bonds": int(len(ev_t)), "broken_fraction": float(len(ev_t) / nbonds)}
    if len(ev_t):
        ts = np.sort(ev_t)
        for q in (0.1, 0.5, 0.9):
            stats[f"t_{int(q * 100)}pct_of_breakages_s"] = float(ts[min(len(ts) - 1, int(q * len(ts)))])
    if "char_onset_time" in last["particles"]:
        onset = last["particles/char_onset_time"][()]
        a, b = onset[pair[ev_b, 0]], onset[pair[ev_b, 1]]
        # the bond's onset: the earlier of its particles' (the run summary's rule); also the later
        # particle's, and the delay quantiles, since the paper does not say which
        for key, bond_onset in (("", np.where(a < 0, b, np.where(b < 0, a, np.minimum(a, b)))),
                                ("_later_particle", np.where((a < 0) | (b < 0), -1.0, np.maximum(a, b)))):
            dt = ev_t - bond_onset
            before = (bond_onset < 0) | (dt < 0)
            within = ~before & (dt <= 0.5)
            stats["breakages_within_0.5s_after_char_onset" + key] = float(within.mean()) if len(ev_t) else 0.0
            stats["breakages_before_char_onset" + key] = float(before.mean()) if len(ev_t) else 0.0
            if (~before).any():
                stats["delay_after_char_onset_q10_q50_q90_s" + key] = [float(v) for v in np.quantile(dt[~before], [0.1, 0.5, 0.9])]
    if "fragments" in h:
        stats["final_fragments"] = int(h["fragments"][-1])
        stats["final_largest_fragment_fraction"] = float(h["largest_fragment_fraction"][-1])
    d = h["surface_temperature"] - h["core_temperature"]
    stats["peak_surface_minus_core_K"] = float(d.max())
    stats["peak_at_s"] = float(t[int(d.argmax())])
    with open(os.path.join(outdir, "structure-stats.json"), "w") as o:
        json.dump(stats, o, indent=2)
    print(json.dumps(stats, indent=2))


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
