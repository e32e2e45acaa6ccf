"""Render-space error of probecut's lights in Blender's Cycles (CPU), against the probe as the world.

    target/bpy-venv/bin/pip install flip-evaluator     # once, beside bpy (.ci/run makes the venv)
    target/bpy-venv/bin/python benches/render_check.py [--probes P,...] [--counts 16,64,256]
        [--samples S] [--methods median,variance,refine,region-angle] [--probecut PATH]

For each probe (default: the ten of sequences/probes and sequences/probes/more), the fixed
scene (a white diffuse sphere, a GGX-0.25 glossy white sphere, a grey diffuse ground; a
160×120 camera; direct light only) is rendered lit by the probe as the world (Blender's
Environment Texture, aligned by blender/probecut_lights.py; negative samples clamped to 0,
as probecut counts them) twice with different seeds, and lit by the lights of each method
and count (seed 3; world black, the lights brought in by blender/probecut_lights.py):

- median, variance: `probecut extract PROBE -n N --split median|variance`;
- refine: `--refine 10` on the variance cut;
- region-angle: the variance cut with each sun's angle set, as before lobes were recorded,
  to the disc of its region's solid angle (the "before" of the lobe);
- dome: `--residual dome`, the key lights (compact sources at the share of N) with the
  residual image as the world.

Printed per probe, method and count, as Markdown rows: the brightness ratio (mean over the
objects' pixels, lights ÷ world), the HDR-FLIP mean (flip-evaluator) over the objects'
pixels, and per object the HDR-FLIP mean and
the relative RMSE (RMS of the pixel difference over the object's mean), against the first
reference; and the reference's own noise (the same measures between the two references).
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

import bpy
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(REPO, "blender"))
sys.path.insert(0, os.path.join(REPO, "tests"))
import probecut_lights  # noqa: E402
from blender_check import empty_cycles_scene  # noqa: E402

W, H = 160, 120
OBJECTS = ("diffuse", "glossy", "ground")
PROBES = [
    "sequences/probes/courtyard.exr",
    "sequences/probes/sunrise.exr",
] + [
    f"sequences/probes/more/{n}.exr"
    for n in ("apartment", "bridge", "dawn", "hall", "lobby", "park", "sunrise", "workshop")
]


def material(name, bsdf, colour, roughness=None):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    nodes = m.node_tree.nodes
    nodes.clear()
    node = nodes.new(bsdf)
    node.inputs["Color"].default_value = (*colour, 1.0)
    if roughness is not None:
        node.distribution = "GGX"
        node.inputs["Roughness"].default_value = roughness
    out = nodes.new("ShaderNodeOutputMaterial")
    m.node_tree.links.new(node.outputs[0], out.inputs["Surface"])
    return m


def scene(samples, seed):
    """The fixed scene, world black; its three objects by name."""
    s = empty_cycles_scene(W, H, samples, seed)
    objects = {}
    for name, location, mat in [
        ("diffuse", (-1.1, 0, 1), material("white diffuse", "ShaderNodeBsdfDiffuse", (0.8, 0.8, 0.8))),
        ("glossy", (1.1, 0, 1), material("glossy", "ShaderNodeBsdfGlossy", (0.8, 0.8, 0.8), 0.25)),
    ]:
        bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0, segments=96, ring_count=48, location=location)
        o = bpy.context.active_object
        bpy.ops.object.shade_smooth()
        o.name = name
        o.data.materials.append(mat)
        objects[name] = o
    bpy.ops.mesh.primitive_plane_add(size=12, location=(0, 0, 0))
    ground = bpy.context.active_object
    ground.name = "ground"
    ground.data.materials.append(material("grey", "ShaderNodeBsdfDiffuse", (0.3, 0.3, 0.3)))
    objects["ground"] = ground
    camera = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    camera.location = (0, -7.5, 3.2)
    camera.rotation_euler = (math.radians(75), 0, 0)
    camera.data.lens = 40
    s.collection.objects.link(camera)
    s.camera = camera
    world = bpy.data.worlds.new("black")
    world.use_nodes = True
    next(n for n in world.node_tree.nodes if n.type == "BACKGROUND").inputs["Color"].default_value = (0, 0, 0, 1)
    s.world = world
    return objects


def render(path):
    s = bpy.context.scene
    s.render.filepath = path
    bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(path)
    px = np.array(image.pixels[:], dtype=np.float32).reshape(H, W, 4)[::-1]
    bpy.data.images.remove(image)
    return px


def masks(tmp):
    """Each object's pixels: the scene with each object an emitter of its own colour."""
    objects = scene(1, 0)
    s = bpy.context.scene
    s.render.filter_size = 0.01
    for k, name in enumerate(OBJECTS):
        m = bpy.data.materials.new(f"id {name}")
        m.use_nodes = True
        nodes = m.node_tree.nodes
        nodes.clear()
        e = nodes.new("ShaderNodeEmission")
        e.inputs["Color"].default_value = tuple(1.0 if c == k else 0.0 for c in range(3)) + (1.0,)
        out = nodes.new("ShaderNodeOutputMaterial")
        m.node_tree.links.new(e.outputs[0], out.inputs["Surface"])
        objects[name].data.materials[0] = m
    px = render(os.path.join(tmp, "ids.exr"))
    return {name: (px[..., k] > 0.5) & (px[..., 3] > 0.999) for k, name in enumerate(OBJECTS)}


def clamped_probe(probe, tmp):
    """The probe with negative samples set to 0, as probecut counts them, as an EXR."""
    image = bpy.data.images.load(os.path.abspath(probe))
    px = np.array(image.pixels[:], dtype=np.float32)
    np.maximum(px, 0.0, out=px)
    image.pixels.foreach_set(px)
    path = os.path.join(tmp, "clamped_" + os.path.basename(probe))
    image.filepath_raw = path
    image.file_format = "OPEN_EXR"
    image.save()
    bpy.data.images.remove(image)
    return path


def region_disc_degrees(region, w, h):
    x0, y0, x1, y1 = region
    omega = 2 * math.pi * (x1 - x0) / w * (math.cos(math.pi * y0 / h) - math.cos(math.pi * y1 / h))
    return min(180.0, math.degrees(2 * math.acos(max(-1.0, min(1.0, 1 - omega / (2 * math.pi))))))


def lights_file(probecut, probe, n, method, tmp):
    path = os.path.join(tmp, f"{method}_{n}.json")
    args = [probecut, "extract", os.path.abspath(probe), "-n", str(n), "-q", "-o", path]
    args += {
        "median": ["--split", "median"],
        "variance": ["--split", "variance"],
        "refine": ["--split", "variance", "--refine", "10"],
        "region-angle": ["--split", "variance"],
        "dome": ["--residual", "dome"],
    }[method]
    subprocess.run(args, check=True)
    if method == "region-angle":
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
        for fr in data["frames"]:
            for light in fr["lights"]:
                light["spread_degrees"] = region_disc_degrees(light["region"], fr["width"], fr["height"])
        with open(path, "w", encoding="utf-8") as f:
            json.dump(data, f)
    return path


def measures(test, reference, object_masks):
    """Brightness ratio over all objects; per object (FLIP mean, relative RMSE)."""
    import flip_evaluator

    ref, tst = reference[..., :3].astype(np.float32), test[..., :3].astype(np.float32)
    error_map, _, _ = flip_evaluator.evaluate(
        np.ascontiguousarray(np.maximum(ref, 0)),
        np.ascontiguousarray(np.maximum(tst, 0)),
        "HDR",
        applyMagma=False,
    )
    error_map = np.asarray(error_map)
    if error_map.ndim == 3:
        error_map = error_map[..., 0]
    every = np.zeros((H, W), bool)
    out = {}
    for name, m in object_masks.items():
        every |= m
        r, t = ref[m].mean(axis=1), tst[m].mean(axis=1)
        out[name] = (float(error_map[m].mean()), float(np.sqrt(np.mean((t - r) ** 2)) / max(r.mean(), 1e-30)))
    ratio = float(tst[every].mean() / ref[every].mean())
    out["all"] = (float(error_map[every].mean()), float("nan"))
    return ratio, out


def row(probe, method, n, ratio, per_object):
    cells = " | ".join(f"{per_object[o][0]:.3f} / {per_object[o][1]:.3f}" for o in OBJECTS)
    return f"| {probe} | {method} | {n} | {ratio:.3f} | {per_object['all'][0]:.3f} | {cells} |"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--probes", default=",".join(PROBES))
    ap.add_argument("--counts", default="16,64,256")
    ap.add_argument("--methods", default="median,variance,refine,region-angle,dome")
    ap.add_argument("--samples", type=int, default=256, help="samples per pixel, every render")
    ap.add_argument("--probecut", default=os.path.join(REPO, "target", "release", "probecut"))
    args = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="probecut_render_")
    object_masks = masks(tmp)
    print(f"Blender {bpy.app.version_string}, Cycles CPU, {W}×{H}, {args.samples} samples, direct light only")
    print("pixels: " + ", ".join(f"{o} {int(m.sum())}" for o, m in object_masks.items()), file=sys.stderr)
    print("| probe | lights | N | brightness | FLIP | " + " | ".join(f"{o}: FLIP / rel. RMSE" for o in OBJECTS) + " |")
    print("|---|---|---|---|---|" + "---|" * len(OBJECTS))
    for probe in args.probes.split(","):
        name = os.path.relpath(os.path.abspath(probe), os.path.join(REPO, "sequences", "probes"))
        name = name[: -len(".exr")] if name.endswith(".exr") else name
        world_image = clamped_probe(probe, tmp)
        references = []
        for seed in (1, 2):
            scene(args.samples, seed)
            probecut_lights.set_world_probe(world_image)
            references.append(render(os.path.join(tmp, f"ref{seed}.exr")))
        ratio, per_object = measures(references[1], references[0], object_masks)
        print(row(name, "reference noise", "–", ratio, per_object), flush=True)
        for method in args.methods.split(","):
            for n in [int(c) for c in args.counts.split(",")]:
                path = lights_file(args.probecut, probe, n, method, tmp)
                scene(args.samples, 3)
                probecut_lights.import_lights(path)
                test = render(os.path.join(tmp, f"{method}_{n}.exr"))
                ratio, per_object = measures(test, references[0], object_masks)
                print(row(name, method, n, ratio, per_object), flush=True)


if __name__ == "__main__":
    main()
