#!/usr/bin/env python3
"""`probecut report --frames` against the extraction of the same frames.

Writes FRAMES half-float ZIP frames of the shipped sunrise probe scaled to 2048x1024 (the
probe turned one column per frame, OpenImageIO), then times, interleaved, REPEATS times
each, on the machine's threads:

- `extract --independent --track` (per-frame median cuts, tracked: the fastest cut);
- `extract --track` (the default: the coherent variance cut, tracked);
- `report --frames` on the first's lights (decodes every frame again and integrates it
  exactly: diffuse and glossy at 256 normals, jitter, flicker, the HTML page).

and prints the medians and the report's ratio to each extraction.

    cargo build --release && python3 benches/report.py [FRAMES] [REPEATS] [PROBECUT]

PROBECUT defaults to target/release/probecut (another build can be timed against it).
Needs `pip install openimageio numpy`. The frames go to a temporary directory.
"""

import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
import OpenImageIO as oiio

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def write_frames(directory, frames):
    buf = oiio.ImageBuf(os.path.join(ROOT, "sequences", "probes", "sunrise.exr"))
    px = buf.get_pixels(oiio.FLOAT)[:, :, :3]
    px = np.repeat(np.repeat(px, 2, axis=0), 2, axis=1)
    h, w, _ = px.shape
    for f in range(frames):
        path = os.path.join(directory, f"frame.{1001 + f}.exr")
        spec = oiio.ImageSpec(w, h, 3, oiio.HALF)
        spec.attribute("compression", "zip")
        out = oiio.ImageOutput.create(path)
        if out is None or not out.open(path, spec):
            sys.exit(f"cannot write {path}: {oiio.geterror()}")
        out.write_image(np.roll(px, f, axis=1))
        out.close()
    return os.path.join(directory, "frame.####.exr")


def timed(args):
    start = time.perf_counter()
    subprocess.run(args, check=True)
    return time.perf_counter() - start


def main():
    frames = int(sys.argv[1]) if len(sys.argv) > 1 else 16
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    probecut = sys.argv[3] if len(sys.argv) > 3 else os.path.join(
        ROOT, "target", "release", "probecut")
    if not os.path.exists(probecut):
        sys.exit("build probecut first: cargo build --release")
    with tempfile.TemporaryDirectory() as d:
        pattern = write_frames(d, frames)
        tracks = os.path.join(d, "tracks.json")
        coherent = os.path.join(d, "coherent.json")
        report = os.path.join(d, "report")
        runs = []
        for _ in range(repeats):
            runs.append((
                timed([probecut, "extract", pattern, "--independent", "--track", "-q",
                       "-o", tracks]),
                timed([probecut, "extract", pattern, "--track", "-q", "-o", coherent]),
                timed([probecut, "report", tracks, "--frames", pattern, "-q", "-o", report]),
            ))
        independent, default, rep = (statistics.median(r[k] for r in runs) for k in range(3))
    print(f"{frames} ZIP frames of 2048x1024, median of {repeats}, {probecut}")
    print()
    print("| `extract --independent --track` | `extract --track` | `report --frames` "
          "| / independent | / default |")
    print("|---:|---:|---:|---:|---:|")
    print(f"| {independent:.2f} s | {default:.2f} s | {rep:.2f} s "
          f"| {rep / independent:.2f}× | {rep / default:.2f}× |")


if __name__ == "__main__":
    main()
