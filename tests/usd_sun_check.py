#!/usr/bin/env python3
"""Checks the lat-long convention end to end with independent tools: OpenImageIO finds the
brightest pixel of a probe, the OpenEXR envmap formula (written out here, not taken from
probecut) gives its direction, and Pixar's USD library gives the direction of the brightest
DistantLight of probecut's export. They must agree within one pixel's angle (pi / H).

    python3 tests/usd_sun_check.py probe.exr lights.usda

OpenEXR lat-long: u = (x + 0.5) / W, v = (y + 0.5) / H, longitude = pi (1 - 2u),
latitude = pi (1/2 - v), direction = (cos lat sin lon, sin lat, cos lat cos lon).
A DistantLight shines along its local -Z, so its local +Z points at the light.
"""
import math
import sys

import numpy as np
import OpenImageIO as oiio
from pxr import Gf, Usd, UsdGeom, UsdLux


def fail(msg):
    print("usd_sun_check:", msg)
    sys.exit(1)


def main(probe, usda):
    img = oiio.ImageInput.open(probe)
    if img is None:
        fail(f"OpenImageIO cannot open {probe}: {oiio.geterror()}")
    pixels = img.read_image(format="float")
    img.close()
    h, w = pixels.shape[:2]
    y_lum = 0.2125 * pixels[:, :, 0] + 0.7154 * pixels[:, :, 1] + 0.0721 * pixels[:, :, 2]
    y, x = np.unravel_index(np.argmax(y_lum), y_lum.shape)
    u, v = (x + 0.5) / w, (y + 0.5) / h
    lon, lat = math.pi * (1 - 2 * u), math.pi * (0.5 - v)
    sun = Gf.Vec3d(math.cos(lat) * math.sin(lon), math.sin(lat), math.cos(lat) * math.cos(lon))

    stage = Usd.Stage.Open(usda)
    if stage is None:
        fail(f"USD cannot open {usda}")
    t = Usd.TimeCode(stage.GetStartTimeCode()) if stage.HasAuthoredTimeCodeRange() else Usd.TimeCode.Default()
    best = None
    for prim in stage.Traverse():
        if not prim.IsA(UsdLux.DistantLight):
            continue
        intensity = UsdLux.DistantLight(prim).GetIntensityAttr().Get(t)
        if best is None or intensity > best[0]:
            xf = UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(t)
            best = (intensity, xf.TransformDir(Gf.Vec3d(0, 0, 1)).GetNormalized(), prim.GetPath())
    if best is None:
        fail(f"{usda} has no DistantLight")
    cos = max(-1.0, min(1.0, Gf.Dot(best[1], sun)))
    angle = math.acos(cos)
    limit = math.pi / h
    print(
        f"usd_sun_check: sun pixel ({x}, {y}) of {w}x{h} -> {tuple(round(c, 4) for c in sun)}; "
        f"brightest light {best[2]} -> {tuple(round(c, 4) for c in best[1])}; "
        f"{math.degrees(angle):.4f} deg apart (limit {math.degrees(limit):.4f})"
    )
    if angle > limit:
        fail("the brightest light is more than one pixel's angle from the sun pixel")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
