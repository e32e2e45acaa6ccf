"""Run by test_blender.py inside Blender's Python (bpy from PyPI): the README's recipe, a
probe cut by the probecut package and brought in as sun lamps, then the lamps checked.

    python blender_lamps.py ROOT PROBE
"""

import math
import sys

import bpy
import mathutils
import numpy as np

import probecut

root, probe = sys.argv[1], sys.argv[2]
sys.path.insert(0, f"{root}/blender")
import probecut_lights  # noqa: E402

# The README's recipe (its "Python" section, the block that imports probecut_lights), run
# as written on the shipped probe: one sun lamp per light.
readme = open(f"{root}/README.md", encoding="utf-8").read()
blocks = [b.split("```")[0] for b in readme.split("```python\n")[1:]]
recipe = next(b for b in blocks if "probecut_lights" in b)
exec(recipe.replace('"probe.exr"', repr(probe)))
lamps = [o for o in bpy.data.collections["probecut lights"].objects]
frame = probecut.read_frame(probe)
lights = probecut.cut(frame)  # the recipe's cut: the defaults, 64 lights

assert len(lamps) == 64, len(lamps)
bpy.context.view_layer.update()

# Every lamp shines along its local −Z, from its light's direction: +Z, in Blender's Z-up
# axes, is the light's Y-up direction (x, y, z) as (x, −z, y).
worst = 0.0
by_track = {int(o["probecut_track"]): o for o in lamps}
for i, (d, rgb) in enumerate(zip(lights.direction, lights.rgb)):
    obj = by_track[i]
    z = obj.matrix_world.to_3x3() @ mathutils.Vector((0.0, 0.0, 1.0))
    want = mathutils.Vector((d[0], -d[2], d[1]))
    worst = max(worst, math.degrees(z.angle(want)))
    lamp = obj.data
    got = [lamp.energy * c for c in lamp.color]
    assert np.allclose(got, np.maximum(rgb, 0.0), rtol=1e-5), (got, rgb)
assert worst < 1e-3, f"a lamp is {worst}° off its light's direction"

# Independently of probecut: the probe's brightest pixel, by the OpenEXR lat-long
# convention, in Blender's axes; the brightest lamp must point within 0.5° of it.
h, w, _ = frame.shape
y_lum = frame @ np.array([0.2125, 0.7154, 0.0721], dtype=np.float32)
y, x = np.unravel_index(np.argmax(y_lum), y_lum.shape)
lam, phi = math.pi * (1 - 2 * (x + 0.5) / w), math.pi * (0.5 - (y + 0.5) / h)
sun = mathutils.Vector((math.cos(phi) * math.sin(lam), -math.cos(phi) * math.cos(lam), math.sin(phi)))
brightest = max(lamps, key=lambda o: o.data.energy)
z = brightest.matrix_world.to_3x3() @ mathutils.Vector((0.0, 0.0, 1.0))
off = math.degrees(z.angle(sun))
assert off < 0.5, f"the brightest lamp is {off}° from the brightest pixel"
print(f"64 sun lamps, directions within {worst:.2e}°, brightest {off:.3f}° from the sun pixel")
