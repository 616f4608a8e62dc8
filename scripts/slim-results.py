#!/usr/bin/env python3
"""Copy what porecompare and structure-figures.py read from a bpm-run results file into a small
HDF5 file: /history (every column), /topology/bond_pair, /events (broken bonds and removed particles; positions
as float32), and the chosen snapshots (particle
position, radius, porosity, mass, temperature, char fraction, char onset; bond radius, status,
break time) -- compressed (shuffle + deflate), bond pairs as int32, bond radii and per-particle
fields other than positions as float32 (HDF5 converts on read, so porecompare --results reads the
slim file as it reads the full one; the float32 fields agree to ~1e-7 relative).

Used to bring the final state of a GPU run back through a size-limited channel.

Usage: slim-results.py RESULTS.h5 OUT.h5 [--snapshots ends|last|all|i,j,k] [--no-events]   (default ends: the first and the last)   (needs h5py, numpy)
"""
import sys

import h5py
import numpy as np

PARTICLE_DOUBLE = {"position", "flags"}  # flags (u8) and rest lengths: what bpm-run's hand-over
# (--structure results.h5:last) reads besides positions and radii
PARTICLE_FLOAT = {"radius", "porosity", "mass", "temperature", "char_fraction", "char_onset_time",
                  "fragment", "external_area"}
BOND_FIELDS = {"radius": np.float32, "status": np.uint8, "broken": np.uint8, "rest_length": np.float64}


def put(dst, name, data, dtype=None):
    a = np.asarray(data)
    if dtype is not None:
        a = a.astype(dtype)
    if a.size < 1024:
        dst.create_dataset(name, data=a)
    else:
        dst.create_dataset(name, data=a, compression="gzip", compression_opts=6, shuffle=True,
                           chunks=True)


def main(src_path, dst_path, which, events=True):
    src = h5py.File(src_path, "r")
    names = sorted(src["/snapshots"].keys()) if "/snapshots" in src else []
    if which == "ends":
        pick = sorted(set(names[:1] + names[-1:]))
    elif which == "last":
        pick = names[-1:]
    elif which == "all":
        pick = names
    else:
        pick = ["%06d" % int(k) for k in which.split(",")]
    with h5py.File(dst_path + ".part", "w") as dst:
        for k, v in src.attrs.items():
            dst.attrs[k] = v
        dst.attrs["slimmed_from"] = src_path
        if "/history" in src:
            h = dst.create_group("history")
            for k, d in src["/history"].items():
                if isinstance(d, h5py.Dataset):
                    put(h, k, d[...])
        pair = src["/topology/bond_pair"][...]
        put(dst, "/topology/bond_pair", pair, np.int32 if pair.max(initial=0) < 2**31 else None)
        if events and "/events" in src:
            for grp in src["/events"].values():
                for k, d in grp.items():
                    a = d[...]
                    put(dst, d.name, a, np.float32 if (k == "position" and a.dtype.kind == "f") else None)
        for name in pick:
            s = src["/snapshots/" + name]
            g = dst.create_group("/snapshots/" + name)
            for k, v in s.attrs.items():
                g.attrs[k] = v
            for k, d in s["particles"].items():
                if k in PARTICLE_DOUBLE:
                    put(g, "particles/" + k, d[...])
                elif k in PARTICLE_FLOAT:
                    put(g, "particles/" + k, d[...], np.float32 if d.dtype.kind == "f" else None)
            for k, d in s["bonds"].items():
                if k in BOND_FIELDS:
                    put(g, "bonds/" + k, d[...], BOND_FIELDS[k])
    import os
    os.replace(dst_path + ".part", dst_path)
    print("%s: %d snapshot(s), %.1f MB" % (dst_path, len(pick), os.path.getsize(dst_path) / 1e6))


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    which = "ends"
    args = sys.argv[3:]
    if "--snapshots" in args:
        which = args[args.index("--snapshots") + 1]
    main(sys.argv[1], sys.argv[2], which, "--no-events" not in args)
