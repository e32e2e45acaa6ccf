#!/usr/bin/env python3
"""probecut against OpenEXR's C++ decoder, side by side on the same files.

For each codec (ZIP, PIZ, DWAB, none) it writes FRAMES half-float frames of the shipped
sunrise probe scaled to 2048x1024 (OpenImageIO, which writes and reads EXR through the
OpenEXR C++ library), then times, on one thread each:

- OpenEXR: OpenImageIO reading every frame's RGB as float (decode only);
- probecut: `probecut extract --threads 1` on the same frames (the whole job: decode,
  sanitise, tables, cut, lights file), once per frame (`--independent`, the median
  split) and once as a sequence (the default: the coherent variance cut).

and prints the median of REPEATS runs and the ratio probecut / OpenEXR per codec.

    cargo build --release && python3 benches/against_openexr.py [FRAMES] [REPEATS] [PROBECUT]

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
PROBECUT = os.path.join(ROOT, "target", "release", "probecut")
CODECS = ["zip", "piz", "dwab", "none"]


def source_pixels():
    """The sunrise probe, pixel-repeated to 2048x1024, RGB float."""
    buf = oiio.ImageBuf(os.path.join(ROOT, "sequences", "probes", "sunrise.exr"))
    px = buf.get_pixels(oiio.FLOAT)[:, :, :3]
    return np.repeat(np.repeat(px, 2, axis=0), 2, axis=1)


def write_frames(directory, codec, pixels, frames):
    paths = []
    h, w, _ = pixels.shape
    for f in range(frames):
        path = os.path.join(directory, f"{codec}.{1001 + f}.exr")
        spec = oiio.ImageSpec(w, h, 3, oiio.HALF)
        spec.attribute("compression", codec)
        out = oiio.ImageOutput.create(path)
        if out is None or not out.open(path, spec):
            sys.exit(f"cannot write {path}: {oiio.geterror()}")
        # A different frame each time: the probe turned by f columns.
        out.write_image(np.roll(pixels, f, axis=1))
        out.close()
        paths.append(path)
    return paths


def time_openexr(paths):
    start = time.perf_counter()
    for p in paths:
        inp = oiio.ImageInput.open(p)
        if inp is None:
            sys.exit(f"cannot read {p}: {oiio.geterror()}")
        inp.read_image(0, 0, 0, 3, oiio.FLOAT)
        inp.close()
    return time.perf_counter() - start


def time_probecut(directory, codec, out, mode):
    pattern = os.path.join(directory, f"{codec}.####.exr")
    start = time.perf_counter()
    subprocess.run(
        [probecut_binary(), "extract", pattern, "--threads", "1", "-q", "-o", out] + mode,
        check=True,
    )
    return time.perf_counter() - start


def probecut_binary():
    return sys.argv[3] if len(sys.argv) > 3 else PROBECUT


def main():
    frames = int(sys.argv[1]) if len(sys.argv) > 1 else 8
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    if not os.path.exists(probecut_binary()):
        sys.exit("build probecut first: cargo build --release")
    # One thread for OpenEXR too: its own pool and OpenImageIO's.
    oiio.attribute("threads", 1)
    oiio.attribute("exr_threads", 1)
    pixels = source_pixels()
    print(f"{frames} frames of 2048x1024 half RGB, one thread each, median of {repeats}, "
          f"{probecut_binary()}")
    print()
    print("| codec | OpenEXR decode (ms/frame) | probecut `--independent` (ms/frame) "
          "| / OpenEXR | probecut, default (ms/frame) | / OpenEXR |")
    print("|---|---:|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as d:
        for codec in CODECS:
            paths = write_frames(d, codec, pixels, frames)
            out = os.path.join(d, f"{codec}.json")
            # Interleaved, so that the machine's load falls on all three alike.
            runs = [(time_openexr(paths), time_probecut(d, codec, out, ["--independent"]),
                     time_probecut(d, codec, out, [])) for _ in range(repeats)]
            exr, per_frame, default = (statistics.median(r[k] for r in runs) for k in range(3))
            ms = lambda t: f"{t / frames * 1000:.1f}"
            print(
                f"| {codec.upper()} | {ms(exr)} | {ms(per_frame)} | {per_frame / exr:.2f}× "
                f"| {ms(default)} | {default / exr:.2f}× |",
                flush=True,
            )


if __name__ == "__main__":
    main()
