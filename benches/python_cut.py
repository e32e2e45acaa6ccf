#!/usr/bin/env python3
"""The Python package's cut against the same cut in Rust, side by side in one run.

A 2048x1024 frame (the shipped sunrise probe, each pixel repeated 2x2) is written as a
float EXR; then, in ROUNDS interleaved rounds, REPEATS calls of `probecut.cut(array)` on
the frame held as a float32 numpy array (the whole call: the array copied into a frame,
sanitised, cut, the lights returned as Python objects) and REPEATS cuts of the same pixels
by examples/cut_timing.rs, two ways: `pipeline::cut_frame` of a frame Rust owns (cut in
place), and `pipeline::cut_rows` of pixels held elsewhere and copied in row by row (the
package's way). Prints the median of each, and Python's against the faster Rust, per
split and light count, then the import
time of the package (median of 9 fresh interpreters, `python -X importtime`).

    cargo build --release --example cut_timing
    python benches/python_cut.py [ROUNDS] [REPEATS]

Needs the package installed (`pip install ./python`), numpy and OpenImageIO.
"""

import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
import OpenImageIO as oiio

import probecut

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RUST = os.path.join(ROOT, "target/release/examples/cut_timing")


def write_float_exr(path, rgb):
    spec = oiio.ImageSpec(rgb.shape[1], rgb.shape[0], 3, oiio.FLOAT)
    spec.attribute("compression", "zip")
    out = oiio.ImageOutput.create(path)
    out.open(path, spec)
    out.write_image(rgb)
    out.close()


def python_ms(frame, lights, split, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        probecut.cut(frame, lights=lights, split=split)
        times.append(1e3 * (time.perf_counter() - start))
    return times


def rust_ms(path, lights, split, repeats):
    """(owned, copied): Rust's cut of a frame it owns, and of pixels copied in row by row."""
    out = subprocess.run(
        [RUST, path, str(lights), split, str(repeats)], capture_output=True, text=True, check=True
    ).stdout
    rows = [tuple(map(float, line.split())) for line in out.splitlines()]
    return [r[0] for r in rows], [r[1] for r in rows]


def import_ms():
    runs = []
    for _ in range(9):
        err = subprocess.run(
            [sys.executable, "-X", "importtime", "-c", "import probecut"],
            capture_output=True,
            text=True,
            check=True,
        ).stderr
        line = next(l for l in err.splitlines() if l.rstrip().endswith("| probecut"))
        runs.append(int(line.split("|")[1]) / 1e3)  # cumulative µs → ms
    return statistics.median(runs)


def main():
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    base = probecut.read_frame(os.path.join(ROOT, "sequences/probes/sunrise.exr"))
    frame = np.ascontiguousarray(np.repeat(np.repeat(base, 2, axis=0), 2, axis=1))
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "sunrise_2048.exr")
        write_float_exr(path, frame)
        # The file holds exactly the array's pixels.
        assert np.array_equal(probecut.read_frame(path), frame)
        print(f"2048x1024 frame, {rounds} interleaved rounds x {repeats} cuts each, 1 thread")
        print(
            "| split | lights | Python `cut(array)` (ms) | Rust, frame owned (ms) "
            "| Rust, pixels copied in (ms) | Python / faster Rust |"
        )
        print("|---|---|---|---|---|---|")
        for split in ("variance", "median"):
            for lights in (16, 64, 256):
                py, owned, copied = [], [], []
                for _ in range(rounds):
                    py += python_ms(frame, lights, split, repeats)
                    o, c = rust_ms(path, lights, split, repeats)
                    owned += o
                    copied += c
                p, o, c = map(statistics.median, (py, owned, copied))
                print(f"| {split} | {lights} | {p:.1f} | {o:.1f} | {c:.1f} | {p / min(o, c):.3f} |")
    print(f"import probecut: {import_ms():.1f} ms (median of 9 interpreters)")


if __name__ == "__main__":
    main()
