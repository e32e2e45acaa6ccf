#!/usr/bin/env python3
"""Writes probecut's fixture sequences with OpenImageIO (an independent, production EXR and
Radiance writer), so the Rust reader is tested against files it did not write itself.

    pip install openimageio==3.2.2.0
    python3 sequences/make_fixtures.py

The outputs are committed; `cargo test` does not need Python. Re-running the script gives the
same files (no randomness without a fixed seed). Every image is lat-long, width = 2 x height,
row 0 at the top (+Y), in OpenEXR's lat-long convention: longitude = pi (1 - 2u), the image
centre looks along +Z, u = 0.25 along +X, column 0 (u = 0) along -Z.
"""
import os
import numpy as np
import OpenImageIO as oiio

HERE = os.path.dirname(os.path.abspath(__file__))


def write(path, rgb, fmt=oiio.HALF, compression="zip", tile=None, channels=None):
    """Writes an H x W x C float array with OpenImageIO; raises on any failure."""
    os.makedirs(os.path.dirname(path), exist_ok=True)
    h, w, c = rgb.shape
    spec = oiio.ImageSpec(w, h, c, fmt)
    if channels:
        spec.channelnames = channels
    # A fixed date: OpenImageIO otherwise stamps the current time (capDate), and re-running
    # the script would change every file.
    spec.attribute("DateTime", "2026:01:01 00:00:00")
    if path.endswith(".exr"):
        spec.attribute("compression", compression)
    if tile:
        spec.tile_width, spec.tile_height = tile
    out = oiio.ImageOutput.create(path)
    if out is None or not out.open(path, spec):
        raise RuntimeError(f"cannot open {path}: {oiio.geterror()}")
    if not out.write_image(np.ascontiguousarray(rgb, dtype=np.float32)):
        raise RuntimeError(f"cannot write {path}: {out.geterror()}")
    out.close()


def read_back(path):
    """What OpenImageIO itself decodes from a file, as float32 H x W x 3."""
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise RuntimeError(f"cannot read {path}: {oiio.geterror()}")
    px = inp.read_image(0, 0, 0, 3, oiio.FLOAT)
    inp.close()
    return np.asarray(px, dtype=np.float32)


def thetas(h):
    return np.pi * (np.arange(h) + 0.5) / h


def sky(w, h):
    """A sky gradient over a dim ground: blue-white above the horizon, grey below."""
    t = thetas(h)[:, None, None] * np.ones((1, w, 1))
    up = np.cos(t)
    zenith = np.array([0.25, 0.45, 1.0])
    horizon = np.array([0.9, 0.9, 0.95])
    a = np.clip(up, 0, 1)
    img = np.where(up > 0, horizon * (1 - a) + zenith * a, np.array([0.12, 0.1, 0.08]))
    return img.astype(np.float32)


def sun_sequence():
    """24 frames, 256 x 128, half ZIP: a small sun 30 degrees above the horizon moving
    one pixel (1.41 degrees of azimuth) per frame over the sky gradient."""
    w, h = 256, 128
    for i in range(24):
        img = sky(w, h)
        cx, cy = 100 + i, 43  # pixel centre of the sun
        yy, xx = np.mgrid[0:h, 0:w]
        disc = (xx - cx) ** 2 + (yy - cy) ** 2 <= 2.0
        img[disc] = np.array([4000.0, 3600.0, 3000.0], dtype=np.float32)
        write(f"{HERE}/sun/sun.{1001 + i:04d}.exr", img, oiio.HALF, "zip")


def interior():
    """A busy interior, 256 x 128, half ZIP: walls of patchy brightness, 20 window and panel
    lights of different sizes and strengths all round, and 40 lamps at irregular places
    (numpy's generator with a fixed seed). Light from many directions at once, the opposite
    of a clear sky with one sun."""
    w, h = 256, 128
    rng = np.random.default_rng(20261214)
    yy, xx = np.mgrid[0:h, 0:w]
    patches = rng.uniform(0.03, 0.6, size=(h // 8, w // 8, 3)).astype(np.float32)
    img = np.repeat(np.repeat(patches, 8, axis=0), 8, axis=1)
    for _ in range(20):
        cx, cy = rng.uniform(0, w), rng.uniform(20, 100)
        hw, hh = rng.uniform(4, 16), rng.uniform(3, 10)
        dx = np.minimum(abs(xx - cx), w - abs(xx - cx))
        img[(dx <= hw) & (abs(yy - cy) <= hh)] = rng.uniform(2, 20) * rng.uniform(0.7, 1.0, 3)
    for _ in range(40):
        cx, cy = rng.uniform(0, w), rng.uniform(3, 60)
        dx = np.minimum(abs(xx - cx), w - abs(xx - cx))
        img[dx**2 + (yy - cy) ** 2 <= 2.0] = rng.uniform(50, 500) * np.array([1.0, 0.85, 0.65])
    write(f"{HERE}/scenes/interior.exr", img.astype(np.float32), oiio.HALF, "zip")


def codec_image():
    """128 x 64: smooth gradients, a sharp bright square and seeded noise, so lossy codecs
    show their error and lossless ones must be exact."""
    w, h = 128, 64
    rng = np.random.default_rng(7)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    img = np.stack([xx / w, yy / h, 0.5 + 0.5 * np.sin(xx / 9.0)], axis=-1)
    img += rng.uniform(0, 0.05, img.shape).astype(np.float32)
    img[20:28, 40:52] = np.array([100.0, 80.0, 60.0])
    return img.astype(np.float32)


LOSSY = {"b44", "b44a", "dwaa", "dwab"}


def codecs():
    """The same image in every compression the exr crate reads, tiled, float, RGBA and .hdr.
    source.f32 holds the half-rounded source (raw float32 little-endian, H x W x 3) and
    source_float.f32 the float source: lossless files must decode to them exactly (checked
    here against OpenImageIO's own decode). Beside each lossy file, <name>.oiio.f32 holds what
    OpenImageIO decodes from it."""
    d = f"{HERE}/codecs"
    img = codec_image()
    half = img.astype(np.float16).astype(np.float32)
    os.makedirs(d, exist_ok=True)
    half.astype("<f4").tofile(f"{d}/source.f32")
    img.astype("<f4").tofile(f"{d}/source_float.f32")
    files = []
    for c in ["none", "rle", "zips", "zip", "piz", "pxr24", "b44", "b44a", "dwaa", "dwab"]:
        files.append((f"{d}/half_{c}.exr", dict(fmt=oiio.HALF, compression=c)))
    files.append((f"{d}/float_zip.exr", dict(fmt=oiio.FLOAT, compression="zip")))
    files.append((f"{d}/float_pxr24.exr", dict(fmt=oiio.FLOAT, compression="pxr24")))
    files.append((f"{d}/tiled_zip.exr", dict(fmt=oiio.HALF, compression="zip", tile=(32, 32))))
    files.append((f"{d}/tiled_piz.exr", dict(fmt=oiio.HALF, compression="piz", tile=(16, 16))))
    for path, kw in files:
        src = img if kw["fmt"] == oiio.FLOAT else half
        write(path, src, **kw)
        back = read_back(path)
        if kw["compression"] in LOSSY or (kw["compression"] == "pxr24" and kw["fmt"] == oiio.FLOAT):
            back.astype("<f4").tofile(path[:-4] + ".oiio.f32")
        elif not np.array_equal(back, src):
            raise RuntimeError(f"{path}: a lossless codec did not round-trip in OpenImageIO")
    alpha = np.concatenate([half, np.full(half.shape[:2] + (1,), 0.5, np.float32)], axis=-1)
    write(f"{d}/rgba_zip.exr", alpha, oiio.HALF, "zip")
    if not np.array_equal(read_back(f"{d}/rgba_zip.exr"), half):
        raise RuntimeError("rgba_zip.exr did not round-trip in OpenImageIO")
    # A single-part file with two layers: plain R,G,B and diffuse.R,G,B (twice as bright).
    layered = np.concatenate([half, 2 * half], axis=-1)
    write(f"{d}/layers.exr", layered, oiio.HALF, "zip",
          channels=["R", "G", "B", "diffuse.R", "diffuse.G", "diffuse.B"])
    write(f"{d}/radiance.hdr", img, oiio.FLOAT)
    read_back(f"{d}/radiance.hdr").astype("<f4").tofile(f"{d}/radiance.oiio.f32")


def hard_cases():
    """Frames that break naive cuts and readers."""
    d = f"{HERE}/hard"
    w, h = 64, 32
    black = np.zeros((h, w, 3), np.float32)
    write(f"{d}/black.exr", black)
    write(f"{d}/constant.exr", np.ones((h, w, 3), np.float32))
    for name, (x, y) in {"hot_top": (10, 0), "hot_bottom": (50, h - 1),
                         "hot_middle": (20, 12)}.items():
        img = black.copy()
        img[y, x] = 1000.0
        write(f"{d}/{name}.exr", img, oiio.FLOAT)
    seam = black.copy()
    seam[16, 0] = 1000.0
    seam[16, w - 1] = 1000.0
    write(f"{d}/hot_seam.exr", seam, oiio.FLOAT)
    nan = np.ones((h, w, 3), np.float32)
    nan[3, 4, 0] = np.nan
    nan[5, 6, 1] = np.nan
    write(f"{d}/nan.exr", nan, oiio.FLOAT)
    inf = np.ones((h, w, 3), np.float32)
    inf[7, 8, 2] = np.inf
    write(f"{d}/inf.exr", inf, oiio.FLOAT)
    neg = np.ones((h, w, 3), np.float32)
    neg[1, 1] = -0.25
    neg[2, 2, 0] = -0.5
    neg[3, 3] = [-1.0, 2.0, 2.0]
    write(f"{d}/negative.exr", neg, oiio.FLOAT)
    write(f"{d}/tiny_2x1.exr", np.array([[[1, 2, 3], [4, 5, 6]]], np.float32), oiio.FLOAT)
    write(f"{d}/tiny_4x2.exr", np.arange(24, dtype=np.float32).reshape(2, 4, 3) + 1, oiio.FLOAT)
    write(f"{d}/wrong_aspect.exr", np.ones((32, 48, 3), np.float32))
    good = f"{d}/constant.exr"
    data = bytearray(open(good, "rb").read())
    open(f"{d}/truncated.exr", "wb").write(data[: len(data) // 2])
    corrupt = bytearray(data)
    for i in range(len(corrupt) // 2, len(corrupt) // 2 + 64):
        corrupt[i] ^= 0x5A
    open(f"{d}/corrupt.exr", "wb").write(corrupt)
    open(f"{d}/not_an_image.exr", "wb").write(b"this is not an EXR file\n")


def huge_header():
    """An EXR whose header declares 1048576 x 524288 (2^39 pixels) but holds no pixels."""
    d = f"{HERE}/hard"
    import struct

    def attr(name, typ, payload):
        return name.encode() + b"\0" + typ.encode() + b"\0" + struct.pack("<i", len(payload)) + payload

    w, h = 1 << 20, 1 << 19
    chlist = b"".join(c.encode() + b"\0" + struct.pack("<iB3xii", 1, 0, 1, 1) for c in "BGR") + b"\0"
    box = struct.pack("<iiii", 0, 0, w - 1, h - 1)
    header = (
        struct.pack("<ii", 20000630, 2)
        + attr("channels", "chlist", chlist)
        + attr("compression", "compression", b"\x00")
        + attr("dataWindow", "box2i", box)
        + attr("displayWindow", "box2i", box)
        + attr("lineOrder", "lineOrder", b"\x00")
        + attr("pixelAspectRatio", "float", struct.pack("<f", 1.0))
        + attr("screenWindowCenter", "v2f", struct.pack("<ff", 0, 0))
        + attr("screenWindowWidth", "float", struct.pack("<f", 1.0))
        + b"\0"
    )
    open(f"{d}/huge_header.exr", "wb").write(header + b"\0" * 64)


def latlong_lookup(img, d):
    """Nearest-pixel radiance of a lat-long image in directions d (... x 3), OpenEXR's map:
    longitude = atan2(x, z), u = (1 - longitude / pi) / 2, v = acos(y) / pi."""
    h, w = img.shape[:2]
    lon = np.arctan2(d[..., 0], d[..., 2])
    u = 0.5 * (1.0 - lon / np.pi)
    v = np.arccos(np.clip(d[..., 1], -1.0, 1.0)) / np.pi
    x = np.clip((u * w).astype(np.int64), 0, w - 1)
    y = np.clip((v * h).astype(np.int64), 0, h - 1)
    return img[y, x]


def disc_from_latlong(img, size, mapping, k=4):
    """A square angular map or mirror ball of a lat-long image, by the formulas of the
    README: a = 2u - 1, b = 1 - 2v, r = sqrt(a^2 + b^2) <= 1; alpha = pi r (angular) or
    2 asin r (mirror ball); direction = (a sin(alpha) / r, b sin(alpha) / r, cos(alpha)).
    Each pixel averages k x k sub-samples; pixels whose centre is outside the disc are 0."""
    out = np.zeros((size, size, 3), np.float64)
    for j in range(k):
        for i in range(k):
            u = (np.arange(size)[None, :] + (i + 0.5) / k) / size
            v = (np.arange(size)[:, None] + (j + 0.5) / k) / size
            a = 2 * u - 1 + 0 * v
            b = 1 - 2 * v + 0 * u
            r = np.sqrt(a * a + b * b)
            rc = np.maximum(np.minimum(r, 1.0), 1e-12)
            alpha = np.pi * rc if mapping == "angular" else 2 * np.arcsin(rc)
            s = np.sin(alpha) / rc
            d = np.stack([a * s, b * s, np.cos(alpha)], axis=-1)
            out += latlong_lookup(img, d) / (k * k)
    u = (np.arange(size)[None, :] + 0.5) / size
    v = (np.arange(size)[:, None] + 0.5) / size
    inside = (2 * u - 1) ** 2 + (1 - 2 * v) ** 2 <= 1.0
    out[~inside] = 0
    return out.astype(np.float32)


def rgb_to_xyz(primaries):
    """RGB -> XYZ of CIE xy primaries ((xr, yr), (xg, yg), (xb, yb), (xw, yw))."""
    cols = np.array([[x / y, 1.0, (1 - x - y) / y] for x, y in primaries[:3]]).T
    xw, yw = primaries[3]
    scale = np.linalg.solve(cols, np.array([xw / yw, 1.0, (1 - xw - yw) / yw]))
    return cols * scale


REC709 = ((0.64, 0.33), (0.30, 0.60), (0.15, 0.06), (0.3127, 0.3290))
ACESCG = ((0.713, 0.293), (0.165, 0.830), (0.128, 0.044), (0.32168, 0.33767))


def interchange():
    """Probes in other mappings and colour spaces, and headers probecut must refuse.
    - angular_*.exr, mirrorball_*.exr: 512 x 512 disc images of the shipped lat-long probes
      (DWAB, like the probes themselves).
    - rec709.exr / acescg.exr: one scene (the courtyard box-filtered to 256 x 128) in Rec. 709
      and, through the 3 x 3 matrix, in ACEScg, float, each with its chromaticities.
    - cube.exr: a cube-map envmap attribute. data_window.exr: data window inside a larger
      display window."""
    d = f"{HERE}/interchange"
    for name in ["courtyard", "sunrise"]:
        probe = read_back(f"{HERE}/probes/{name}.exr")
        for mapping in ["angular", "mirrorball"]:
            write(f"{d}/{mapping}_{name}.exr", disc_from_latlong(probe, 512, mapping), oiio.HALF, "dwab")
    court = np.maximum(read_back(f"{HERE}/probes/courtyard.exr"), 0).astype(np.float64)
    scene = court.reshape(128, 4, 256, 4, 3).mean(axis=(1, 3))
    m = np.linalg.solve(rgb_to_xyz(ACESCG), rgb_to_xyz(REC709))  # Rec. 709 -> ACEScg
    for name, prim, rgb in [("rec709", REC709, scene), ("acescg", ACESCG, scene @ m.T)]:
        path = f"{d}/{name}.exr"
        os.makedirs(d, exist_ok=True)
        spec = oiio.ImageSpec(256, 128, 3, oiio.FLOAT)
        spec.attribute("DateTime", "2026:01:01 00:00:00")
        spec.attribute("compression", "zip")
        spec.attribute("chromaticities", oiio.TypeDesc("float[8]"), tuple(c for xy in prim for c in xy))
        out = oiio.ImageOutput.create(path)
        if out is None or not out.open(path, spec) or not out.write_image(np.ascontiguousarray(rgb, np.float32)):
            raise RuntimeError(f"cannot write {path}: {oiio.geterror()}")
        out.close()
    small = sky(64, 32)
    spec = oiio.ImageSpec(64, 32, 3, oiio.HALF)
    spec.attribute("DateTime", "2026:01:01 00:00:00")
    spec.attribute("textureformat", "CubeFace Environment")
    out = oiio.ImageOutput.create(f"{d}/cube.exr")
    if out is None or not out.open(f"{d}/cube.exr", spec) or not out.write_image(small):
        raise RuntimeError(f"cannot write cube.exr: {oiio.geterror()}")
    out.close()
    spec = oiio.ImageSpec(60, 28, 3, oiio.HALF)
    spec.x, spec.y = 2, 2
    spec.full_x, spec.full_y, spec.full_width, spec.full_height = 0, 0, 64, 32
    spec.attribute("DateTime", "2026:01:01 00:00:00")
    out = oiio.ImageOutput.create(f"{d}/data_window.exr")
    if out is None or not out.open(f"{d}/data_window.exr", spec) or not out.write_image(small[2:30, 2:62].copy()):
        raise RuntimeError(f"cannot write data_window.exr: {oiio.geterror()}")
    out.close()


if __name__ == "__main__":
    sun_sequence()
    interior()
    codecs()
    hard_cases()
    huge_header()
    interchange()
    print("fixtures written under", HERE)
