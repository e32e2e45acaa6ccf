#!/usr/bin/env python3
"""Peak memory of `probecut extract` on one frame, at 2K, 8K and 16K.

For each width (2048, 8192, 16384; height half of it) it writes one half-float ZIP frame of
the shipped sunrise probe, pixel-repeated to that size (OpenImageIO), then runs
`probecut extract --threads 1` on it under `/usr/bin/time -v`, once with each split (the
median split is a single frame's default, the variance split a sequence's), and prints the
peak resident set size against the size of the frame as f32 RGB (what the decoder must
hold), and the wall time.

    cargo build --release && python3 benches/memory.py [WIDTH ...]

Needs `pip install openimageio numpy` and GNU time. The 16K frame needs about 5 GB of free
memory to write and 3 GB to cut. The frames go to a temporary directory.
"""

import os
import re
import subprocess
import sys
import tempfile

import numpy as np
import OpenImageIO as oiio

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PROBECUT = os.path.join(ROOT, "target", "release", "probecut")
MIB = 1024 * 1024


def write_frame(path, width):
    """The sunrise probe (1024x512), pixel-repeated to width x width/2, as half ZIP."""
    buf = oiio.ImageBuf(os.path.join(ROOT, "sequences", "probes", "sunrise.exr"))
    px = buf.get_pixels(oiio.FLOAT)[:, :, :3]
    k = width // px.shape[1]
    px = np.repeat(np.repeat(px, k, axis=0), k, axis=1)
    spec = oiio.ImageSpec(px.shape[1], px.shape[0], 3, oiio.HALF)
    spec.attribute("compression", "zip")
    out = oiio.ImageOutput.create(path)
    if out is None or not out.open(path, spec):
        sys.exit(f"cannot write {path}: {oiio.geterror()}")
    out.write_image(px)
    out.close()


def peak(frame, split, out):
    """Peak RSS (bytes) and wall time (s) of extracting `frame` on one thread."""
    r = subprocess.run(
        ["/usr/bin/time", "-v", PROBECUT, "extract", frame, "--threads", "1", "-q",
         "--split", split,
         "--max-pixels", str(1 << 30), "--max-memory", "20G", "-o", out],
        capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"probecut failed on {frame}: {r.stderr}")
    rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", r.stderr)[1]) * 1024
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", r.stderr)[1]
    seconds = sum(float(p) * 60 ** i for i, p in enumerate(reversed(wall.split(":"))))
    return rss, seconds


def main():
    widths = [int(w) for w in sys.argv[1:]] or [2048, 8192, 16384]
    print("| frame | split | f32 RGB frame | peak RSS | peak / frame | wall |")
    print("|---|---|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as d:
        for w in widths:
            frame = os.path.join(d, f"sunrise_{w}.exr")
            write_frame(frame, w)
            size = w * (w // 2) * 3 * 4
            for split in ["median", "variance"]:
                rss, seconds = peak(frame, split, os.path.join(d, "lights.json"))
                print(f"| {w}×{w // 2} | {split} | {size / MIB:.0f} MiB | {rss / MIB:.0f} MiB | "
                      f"{rss / size:.2f}× | {seconds:.1f} s |", flush=True)
            os.remove(frame)


if __name__ == "__main__":
    main()
