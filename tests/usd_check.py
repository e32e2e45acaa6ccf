#!/usr/bin/env python3
"""Opens a probecut .usda with Pixar's own USD library (pip install usd-core) and checks it
against the lights JSON it was written beside: light count, orientation, colour x intensity,
angle (the light's lobe), time samples. Exit 0 when everything matches; otherwise prints what differs, exit 1.

    python3 tests/usd_check.py lights.usda lights.json [FPS]

Also: the layer's defaultPrim composes the lights when another stage references the file
with no prim path, and an animated layer runs at FPS (default 24) frames per second.
"""
import json
import os
import sys

from pxr import Gf, Usd, UsdGeom, UsdLux



def fail(msg):
    print("usd_check:", msg)
    sys.exit(1)


def close(a, b, tol):
    return all(abs(x - y) <= tol * max(1.0, abs(y)) for x, y in zip(a, b))


def check_dome(stage, usda, frames):
    """With --residual dome: one DomeLight, latlong, intensity 1, whose texture at each
    frame resolves (through USD's own resolver) to that frame's residual image, which
    exists; and none without it."""
    domes = [p for p in stage.Traverse() if p.IsA(UsdLux.DomeLight)]
    named = [f for f in frames if (f.get("residual") or {}).get("dome")]
    if not named:
        if domes:
            fail("a DomeLight without a residual dome in the JSON")
        return
    if len(domes) != 1:
        fail(f"{len(domes)} DomeLights for the residual dome")
    dome = UsdLux.DomeLight(domes[0])
    if dome.GetTextureFormatAttr().Get() != "latlong" or dome.GetIntensityAttr().Get() != 1:
        fail("the residual DomeLight is not latlong at intensity 1")
    base = os.path.dirname(os.path.abspath(usda))
    for f in named:
        asset = dome.GetTextureFileAttr().Get(Usd.TimeCode(f["frame"]))
        want = os.path.join(base, f["residual"]["dome"])
        if os.path.abspath(asset.resolvedPath) != want or not os.path.isfile(want):
            fail(f"frame {f['frame']}: the dome's texture is {asset.resolvedPath!r}, want {want}")
    print(f"usd_check: the residual DomeLight resolves to {len(named)} images")


def check_reference(usda, want):
    """A plain reference (no prim path) to the file composes its defaultPrim's lights."""
    stage = Usd.Stage.CreateInMemory()
    prim = stage.DefinePrim("/Shot/Lights")
    prim.GetReferences().AddReference(usda)
    got = [p for p in Usd.PrimRange(prim) if p.IsA(UsdLux.DistantLight)]
    if len(got) != want:
        fail(f"a reference to {usda} composes {len(got)} DistantLights, want {want}")


def main(usda, lights_json, fps=24.0):
    data = json.load(open(lights_json))
    stage = Usd.Stage.Open(usda)
    if stage is None:
        fail(f"USD cannot open {usda}")
    if not stage.HasDefaultPrim() or stage.GetDefaultPrim().GetName() != "ProbeLights":
        fail("the layer has no defaultPrim ProbeLights")
    if UsdGeom.GetStageUpAxis(stage) != UsdGeom.Tokens.y:
        fail("upAxis is not Y")
    lights = [p for p in stage.Traverse() if p.IsA(UsdLux.DistantLight)]
    frames = data["frames"]
    animated = len(frames) > 1
    by_track = {}
    for f in frames:
        for l in f["lights"]:
            by_track.setdefault(l.get("track"), []).append((f, l))
    want = len(by_track) if animated else len(frames[0]["lights"])
    if len(lights) != want:
        fail(f"{len(lights)} DistantLights, the JSON has {want}")
    checked = 0
    for prim in lights:
        light = UsdLux.DistantLight(prim)
        if not light.GetNormalizeAttr().Get():
            fail(f"{prim.GetPath()}: inputs:normalize is not true")
        if animated:
            track = prim.GetAttribute("probecut:track").Get()
            samples = by_track.get(track)
            if samples is None:
                fail(f"{prim.GetPath()}: track {track} is not in the JSON")
            present = {f["frame"] for f, _ in samples}
            for f in frames:
                if f["frame"] not in present:
                    t = Usd.TimeCode(f["frame"])
                    if light.GetIntensityAttr().Get(t) != 0:
                        fail(f"{prim.GetPath()}: lit at frame {f['frame']} where the track has no light")
        else:
            index = [p for p in lights].index(prim)
            samples = [(frames[0], frames[0]["lights"][index])]
        for f, l in samples:
            t = Usd.TimeCode(f["frame"]) if animated else Usd.TimeCode.Default()
            xf = UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(t)
            # The light shines along its local -Z: local +Z points at the light.
            to_light = xf.TransformDir(Gf.Vec3d(0, 0, 1)).GetNormalized()
            if not close(to_light, l["direction"], 1e-5):
                fail(f"{prim.GetPath()} frame {f['frame']}: +Z is {to_light}, direction {l['direction']}")
            colour = light.GetColorAttr().Get(t)
            intensity = light.GetIntensityAttr().Get(t)
            rgb = [c * intensity for c in colour]
            if not close(rgb, l["rgb"], 1e-5):
                fail(f"{prim.GetPath()} frame {f['frame']}: colour x intensity {rgb}, rgb {l['rgb']}")
            m = max(l["rgb"])
            if abs(intensity - m) > 1e-5 * max(1.0, m) or max(colour) > 1 + 1e-6:
                fail(f"{prim.GetPath()}: intensity {intensity}, colour {colour}, largest of rgb {m}")
            a = light.GetAngleAttr().Get(t)
            if abs(a - l["spread_degrees"]) > 1e-3 * max(1.0, l["spread_degrees"]) or a > 180:
                fail(f"{prim.GetPath()}: angle {a}, lobe {l['spread_degrees']}")
            checked += 1
    check_dome(stage, usda, frames)
    check_reference(usda, len(lights))
    if animated:
        if stage.GetStartTimeCode() != frames[0]["frame"] or stage.GetEndTimeCode() != frames[-1]["frame"]:
            fail("start/end time codes are not the first and last frames")
        if stage.GetTimeCodesPerSecond() != fps or stage.GetFramesPerSecond() != fps:
            fail(f"{stage.GetTimeCodesPerSecond()} time codes and {stage.GetFramesPerSecond()} frames per second, want {fps}")
    print(f"usd_check: {len(lights)} DistantLights, {checked} light samples match the JSON")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], *(float(a) for a in sys.argv[3:4]))
