"""probecut's lights in real Blender (bpy, Cycles on the CPU), through blender/probecut_lights.py.

usage: python blender_check.py PROBE.exr STILL.json SHOT.json KEYS.json KEYS_SHOT.json

- STILL.json, the lights of PROBE.exr, lights a white diffuse sphere (Cycles, 64×48, 32
  samples, no bounces, seen from two opposite sides); the same sphere lit by PROBE.exr as
  the world (the add-on's aligned Environment Texture, world strength 1) is the reference.
  Mean brightness within 3%; the image differs from the reference by less than a tenth of
  what the same world without the alignment gives (so the world and the lights agree on
  where the light comes from, as Blender renders it).
- The brightest sun points within 0.5° of the probe's brightest pixel, its direction by
  OpenEXR's lat-long convention (image read by Blender's OpenEXR), in Blender's Z-up axes.
- SHOT.json, a tracked shot with lights born and dying: at every frame each lamp's
  strength, colour and angle, as Blender evaluates its animation, are the file's, and 0
  where its track has no light.
- KEYS.json, PROBE.exr's key lights with a residual dome (`extract --residual dome`):
  the residual as the world plus the keys render the sphere as the probe does (128
  samples, seeds of their own), within the reference's own noise (two seeds) plus 1% of
  the mean; and the residual images of
  KEYS_SHOT.json (a few frames) are the world's image at each of their frames.
"""

import json
import math
import os
import sys
import tempfile

import bpy
import mathutils
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "blender"))
import probecut_lights  # noqa: E402

W, H, SAMPLES = 64, 48, 32
# The dome's check compares two noisy renders: more samples, so that what differs is the
# lights, not the noise.
DOME_SAMPLES = 128


def empty_cycles_scene(width, height, samples, seed):
    """A new empty scene rendered by Cycles on the CPU: `samples` per pixel, no adaptive
    sampling, no denoising, direct light only; transparent film; 32-bit EXR output."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.use_adaptive_sampling = False
    scene.cycles.use_denoising = False
    scene.cycles.max_bounces = 0
    scene.cycles.seed = seed
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = True
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    return scene


def fresh_scene(samples=SAMPLES):
    scene = empty_cycles_scene(W, H, samples, 1)
    bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0, segments=96, ring_count=48)
    sphere = bpy.context.active_object
    bpy.ops.object.shade_smooth()
    material = bpy.data.materials.new("white diffuse")
    material.use_nodes = True
    nodes = material.node_tree.nodes
    nodes.clear()
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (0.8, 0.8, 0.8, 1.0)
    out = nodes.new("ShaderNodeOutputMaterial")
    material.node_tree.links.new(diffuse.outputs["BSDF"], out.inputs["Surface"])
    sphere.data.materials.append(material)
    camera = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    camera.data.type = "ORTHO"
    camera.data.ortho_scale = 2.4
    scene.collection.objects.link(camera)
    scene.camera = camera
    world = bpy.data.worlds.new("black")
    world.use_nodes = True
    next(n for n in world.node_tree.nodes if n.type == "BACKGROUND").inputs[
        "Color"
    ].default_value = (0, 0, 0, 1)
    scene.world = world
    return scene


def render(scene, path):
    """RGBA pixels (H×W×4, top row first) of the sphere seen from −Y and from +Y."""
    views = []
    for k, (location, rotation) in enumerate(
        [((0, -5, 0), (math.pi / 2, 0, 0)), ((0, 5, 0), (math.pi / 2, 0, math.pi))]
    ):
        scene.camera.location = location
        scene.camera.rotation_euler = rotation
        views.append(render_once(scene, f"{path}.{k}"))
    return np.stack(views)


def render_once(scene, path):
    """RGBA pixels of one render of `scene` (top row first)."""
    scene.render.filepath = f"{path}.exr"
    bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(scene.render.filepath)
    w, h = image.size
    px = np.array(image.pixels[:], dtype=np.float64).reshape(h, w, 4)[::-1]
    bpy.data.images.remove(image)
    return px


def brightest_pixel_direction(probe):
    """Blender-axes direction of the probe's brightest pixel by OpenEXR's lat-long map."""
    image = bpy.data.images.load(probe)
    w, h = image.size
    px = np.array(image.pixels[:], dtype=np.float64).reshape(h, w, 4)[::-1]
    bpy.data.images.remove(image)
    y_lum = 0.2125 * px[..., 0] + 0.7154 * px[..., 1] + 0.0721 * px[..., 2]
    y, x = np.unravel_index(np.argmax(y_lum), y_lum.shape)
    u, v = (x + 0.5) / w, (y + 0.5) / h
    lon, lat = math.pi * (1 - 2 * u), math.pi * (0.5 - v)
    d = (math.cos(lat) * math.sin(lon), math.sin(lat), math.cos(lat) * math.cos(lon))
    return probecut_lights.blender_direction(d).normalized()


def check_still(probe, still):
    tmp = tempfile.mkdtemp()
    scene = fresh_scene()
    lamps = probecut_lights.import_lights(still)
    lit = render(scene, os.path.join(tmp, "lights"))
    sun = lamps[0].matrix_world.to_3x3() @ mathutils.Vector((0, 0, 1))
    off = math.degrees(sun.angle(brightest_pixel_direction(probe)))
    print(f"brightest sun {lamps[0].name}: {off:.3f}° from the probe's brightest pixel")
    assert off < 0.5, f"the brightest sun is {off:.3f}° from the probe's brightest pixel"

    scene = fresh_scene()
    world = probecut_lights.set_world_probe(probe)
    reference = render(scene, os.path.join(tmp, "world"))
    mapping = next(n for n in world.node_tree.nodes if n.type == "MAPPING")
    mapping.inputs["Rotation"].default_value = (0.0, 0.0, 0.0)
    unaligned = render(scene, os.path.join(tmp, "unaligned"))

    mask = (reference[..., 3] > 0.999) & (lit[..., 3] > 0.999)
    assert mask.sum() > 0.5 * math.pi / 4 * 2 * W * H * (2 / 2.4) ** 2, "the sphere is not in view"
    rgb = lambda a: a[..., :3][mask]  # noqa: E731
    ratio = rgb(lit).mean() / rgb(reference).mean()
    scale = rgb(reference).mean()
    diff = np.abs(rgb(lit) - rgb(reference)).mean() / scale
    wrong = np.abs(rgb(unaligned) - rgb(reference)).mean() / scale
    print(
        f"lights ÷ world mean brightness {ratio:.4f}; mean |lights − world| {diff:.4f}, "
        f"unaligned world {wrong:.4f} (of the mean)"
    )
    assert abs(ratio - 1) <= 0.03, f"the lights render {ratio:.4f}× the world's brightness"
    assert diff < 0.1 * wrong, f"the lights differ from the world by {diff:.4f}, unaligned {wrong:.4f}"


def check_shot(shot):
    fresh_scene()
    with open(shot, encoding="utf-8") as f:
        data = json.load(f)
    lamps = {o["probecut_track"]: o for o in probecut_lights.import_lights(shot)}
    frames = data["frames"]
    tracks = {l["track"] for f in frames for l in f["lights"]}
    assert set(lamps) == tracks, "one lamp per track"
    born_or_dying = [t for t in tracks if any(t not in {l["track"] for l in f["lights"]} for f in frames)]
    assert born_or_dying, "the shot has no births or deaths"
    scene = bpy.context.scene
    checked = 0
    for f in frames:
        scene.frame_set(int(f["frame"]))
        here = {l["track"]: l for l in f["lights"]}
        for t, obj in lamps.items():
            lamp = obj.data
            if t not in here:
                assert lamp.energy == 0.0, f"frame {f['frame']}: absent track {t} shines {lamp.energy}"
                continue
            strength, colour, angle = probecut_lights.sun_values(here[t])
            assert math.isclose(lamp.energy, strength, rel_tol=1e-5), (f["frame"], t, lamp.energy, strength)
            assert all(math.isclose(a, b, rel_tol=1e-5, abs_tol=1e-6) for a, b in zip(lamp.color, colour))
            assert math.isclose(lamp.angle, angle, rel_tol=1e-5, abs_tol=1e-7)
            d = probecut_lights.blender_direction(here[t]["direction"]).normalized()
            z = obj.matrix_world.to_3x3() @ mathutils.Vector((0, 0, 1))
            assert math.degrees(z.angle(d)) < 0.01, (f["frame"], t)
            checked += 1
    print(f"shot: {len(frames)} frames, {len(tracks)} tracks ({len(born_or_dying)} born or dying), {checked} lights match")


def check_residual(probe, keys, keys_shot):
    tmp = tempfile.mkdtemp()
    scene = fresh_scene(DOME_SAMPLES)
    probecut_lights.set_world_probe(probe)
    reference = render(scene, os.path.join(tmp, "world"))
    scene.cycles.seed = 2
    again = render(scene, os.path.join(tmp, "world2"))
    scene = fresh_scene(DOME_SAMPLES)
    scene.cycles.seed = 3  # noise of its own, not the reference's
    lamps = probecut_lights.import_lights(keys)
    assert scene.world.name.startswith("probecut residual"), "the residual is not the world"
    dome = render(scene, os.path.join(tmp, "dome"))
    mask = (reference[..., 3] > 0.999) & (dome[..., 3] > 0.999)
    rgb = lambda a: a[..., :3][mask]  # noqa: E731
    scale = rgb(reference).mean()
    ratio = rgb(dome).mean() / scale
    diff = np.abs(rgb(dome) - rgb(reference)).mean() / scale
    noise = np.abs(rgb(again) - rgb(reference)).mean() / scale
    print(
        f"dome + {len(lamps)} keys ÷ world {ratio:.4f}; mean |dome + keys − world| {diff:.4f}, "
        f"the world's own noise {noise:.4f} (of the mean)"
    )
    assert diff <= noise + 0.01, f"dome + keys differ by {diff:.4f}, the reference's noise is {noise:.4f}"

    # The residual sequence as Cycles sees it: the world through a panoramic camera at
    # each frame is the world of that frame's image alone, and not another frame's.
    with open(keys_shot, encoding="utf-8") as f:
        data = json.load(f)
    base = os.path.dirname(os.path.abspath(keys_shot))
    stills = [os.path.join(base, f["residual"]["dome"]) for f in data["frames"]]
    numbers = [int(f["frame"]) for f in data["frames"]]

    def panorama(world, frame, name):
        scene = empty_cycles_scene(256, 128, 4, 1)
        scene.render.film_transparent = False
        camera = bpy.data.objects.new("pano", bpy.data.cameras.new("pano"))
        camera.data.type = "PANO"
        camera.data.panorama_type = "EQUIRECTANGULAR"
        camera.rotation_euler = (math.pi / 2, 0, 0)
        scene.collection.objects.link(camera)
        scene.camera = camera
        world()
        scene.frame_set(frame)
        return render_once(scene, os.path.join(tmp, name))[..., :3]

    for k in (0, len(numbers) - 1):
        played = panorama(lambda: probecut_lights.import_lights(keys_shot), numbers[k], f"seq{k}")
        own = panorama(lambda: probecut_lights.set_world_probe(stills[k]), numbers[k], f"own{k}")
        other = panorama(
            lambda: probecut_lights.set_world_probe(stills[len(numbers) - 1 - k]), numbers[k], f"other{k}"
        )
        same, apart = np.abs(played - own).max(), np.abs(played - other).max()
        print(f"residual sequence at frame {numbers[k]}: {same:.3g} from its own image, {apart:.3g} from another's")
        assert same <= 1e-6 * max(1.0, np.abs(own).max()), f"frame {numbers[k]} shows another image"
        assert apart > 0, "the residual frames are alike: the check cannot tell them apart"


def main():
    probe, still, shot, keys, keys_shot = sys.argv[1:6]
    print(f"Blender {bpy.app.version_string}")
    check_still(probe, still)
    check_shot(shot)
    check_residual(probe, keys, keys_shot)


if __name__ == "__main__":
    main()
