#!/usr/bin/env python3
"""Render porecompare's report.html in headless Chromium and check what it drew.

    python3 scripts/screenshot-report.py DIR/report.html shot.png [--width 1300 --height 6000]

Takes a full-page screenshot (chromium --headless --screenshot), decodes the PNG here (zlib, the
five PNG row filters) and checks that the page is not blank and that both kinds of content were
drawn: the inline SVG plots (pixels of the model curve's colour #d9822b) and the embedded PNG slices
(pixels of the slices' pore blue, 30/60/140). Exit 0 and a one-line summary, or 1 with the reason.
"""
import os, shutil, struct, subprocess, sys, tempfile, zlib


def decode_png(path):
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    p, idat, w = 8, b"", 0
    while p < len(data):
        n = struct.unpack(">I", data[p:p + 4])[0]
        t, body = data[p + 4:p + 8], data[p + 8:p + 8 + n]
        if t == b"IHDR":
            w, h, depth, colour = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and colour in (2, 6), (depth, colour)
            bpp = 3 if colour == 2 else 4
        elif t == b"IDAT":
            idat += body
        p += 12 + n
    raw, stride = zlib.decompress(idat), w * bpp
    rows, prev = [], bytearray(stride)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b, c = prev[i], prev[i - bpp] if i >= bpp else 0
            if f == 1: line[i] = (line[i] + a) & 255
            elif f == 2: line[i] = (line[i] + b) & 255
            elif f == 3: line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    return w, h, bpp, rows


def main():
    args = sys.argv[1:]
    report, shot = args[0], args[1]
    width = int(args[args.index("--width") + 1]) if "--width" in args else 1300
    height = int(args[args.index("--height") + 1]) if "--height" in args else 6000
    browser = next((shutil.which(b) for b in ("chromium", "chromium-browser", "google-chrome") if shutil.which(b)), None)
    if not browser:
        print("screenshot-report: no chromium found (Debian: apt install chromium)")
        return 1
    with tempfile.TemporaryDirectory() as profile:
        r = subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                            "--user-data-dir=" + profile, "--window-size=%d,%d" % (width, height),
                            "--screenshot=" + os.path.abspath(shot), "file://" + os.path.abspath(report)],
                           capture_output=True, text=True, timeout=120)
    if r.returncode != 0 or not os.path.exists(shot):
        print("screenshot-report: chromium failed (rc %d): %s" % (r.returncode, r.stderr[-500:]))
        return 1
    w, h, bpp, rows = decode_png(shot)
    counts = {"curve": 0, "pore": 0, "ink": 0}
    for row in rows:
        for x in range(0, w * bpp, bpp):
            px = row[x:x + 3]
            if px != b"\xff\xff\xff": counts["ink"] += 1
            if px == b"\xd9\x82\x2b": counts["curve"] += 1
            if px == b"\x1e\x3c\x8c": counts["pore"] += 1
    ok = counts["ink"] > 0.02 * w * h and counts["curve"] > 50 and counts["pore"] > 500
    print("screenshot-report: %s %dx%d, %.1f %% inked, %d curve and %d pore-blue pixels: %s" % (
        shot, w, h, 100.0 * counts["ink"] / (w * h), counts["curve"], counts["pore"], "ok" if ok else "FAILED"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
