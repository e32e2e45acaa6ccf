"""probecut lights in Blender: sun lamps from a probecut lights file, keyed on every frame.

A Blender add-on (File > Import > probecut lights (.json)) and a module for Blender's
Python (the Blender application, or `bpy` from PyPI):

    import probecut_lights
    probecut_lights.import_lights("lights.json")          # one sun lamp per track
    probecut_lights.set_world_probe("probe.exr")          # optional: the probe as the world

Why not `bpy.ops.wm.usd_import` on probecut's USD layer: Blender's USD importer (5.0)
multiplies every DistantLight's intensity by 4, doubles its angle, reads intensity, colour
and angle once (never animated), and its Environment Texture convention is 90° off
UsdLux's DomeLight. See docs/outputs.md. This module reads the lights file itself:

- Strength: a probecut light's `rgb` is Σ L·dΩ over its region, the irradiance it gives a
  surface facing it. A Blender sun's Strength × Color is exactly that irradiance (W/m²,
  the units in which a world of radiance L gives ∫ L cos θ dΩ), so Strength = max(rgb)
  and Color = rgb / Strength.
- Angle: the light's lobe, `spread_degrees` (the uniform disc with the same mean
  resultant length as its energy), at most 180°.
- Direction: probecut's directions follow OpenEXR's lat-long convention in USD's Y-up
  axes; Blender is Z-up, and a Y-up direction (x, y, z) is Blender's (x, −z, y) (what
  Blender's USD importer does to a Y-up stage). A sun shines along its local −Z, so its
  +Z is turned to the light's direction.
- Time: every file frame is a scene frame. Each track gets one lamp whose energy, colour,
  angle and orientation are keyed on every frame of the file (linear interpolation), with
  Strength 0 where the track has no light, so lamps are born and die at zero.
- Residual: a file written with `extract --residual dome` holds each frame's key lights
  and a residual lat-long image per frame (lights + residual = the frame); its images
  become the world, as an image sequence ([`set_world_residual`]).
- World: Blender's Environment Texture puts an equirectangular image's centre on +X;
  OpenEXR's convention (and the lights) put it on −Y in Blender's axes. A Mapping node
  rotating the lookup by +90° about Z aligns them ([`align_world`]).
"""

import json
import math
import os

import bpy
import mathutils

bl_info = {
    "name": "probecut lights",
    "author": "probecut",
    "version": (1, 0, 0),
    "blender": (4, 2, 0),
    "location": "File > Import > probecut lights (.json)",
    "description": "Sun lamps from a probecut lights file, keyed on every frame",
    "category": "Import-Export",
}

LUMINANCE = (0.2125, 0.7154, 0.0721)


class ProbecutError(Exception):
    """A lights file this module cannot bring in, with what is wrong."""


def blender_direction(d):
    """A probecut (Y-up, OpenEXR lat-long) direction in Blender's Z-up axes."""
    return mathutils.Vector((d[0], -d[2], d[1]))


def sun_values(light):
    """(strength, colour, angle in radians) of a lights-file light as a Blender sun."""
    rgb = [max(0.0, float(c)) for c in light["rgb"]]
    strength = max(rgb)
    colour = tuple(c / strength for c in rgb) if strength > 0.0 else (1.0, 1.0, 1.0)
    spread = light.get("spread_degrees")
    if spread is None:
        raise ProbecutError(
            "the lights file has no spread_degrees (written by an older probecut); "
            "extract it again"
        )
    return strength, colour, math.radians(min(180.0, max(0.0, float(spread))))


def load(path):
    """The lights file at `path`, checked: its frames, each light with a track id when
    there is more than one frame. `path` may also be what the probecut Python package
    returns: a `LightsFile` (from `probecut.extract`) or one frame's `Lights` (from
    `probecut.cut`)."""
    if hasattr(path, "to_json"):
        data = json.loads(path.to_json())
        if isinstance(data, dict) and "lights" in data and "frames" not in data:
            data = {"frames": [data]}
        path = "<probecut lights>"
    else:
        try:
            with open(path, encoding="utf-8") as f:
                data = json.load(f)
        except (OSError, ValueError) as e:
            raise ProbecutError(f"{path}: cannot read the lights file: {e}") from e
    frames = data.get("frames") if isinstance(data, dict) else None
    if not isinstance(frames, list) or not frames:
        raise ProbecutError(f"{path}: not a probecut lights file (no frames)")
    if len(frames) > 1 and any("track" not in l for f in frames for l in f["lights"]):
        raise ProbecutError(
            f"{path}: a lights file of several frames needs track ids (run `probecut track`)"
        )
    return data


def _tracks(frames):
    """{track id: {frame number: light}}; an untracked single frame's lights are numbered."""
    tracks = {}
    for f in frames:
        for i, light in enumerate(f["lights"]):
            tracks.setdefault(light.get("track", i), {})[int(f["frame"])] = light
    return tracks


def import_lights(path, collection_name="probecut lights", set_frame_range=True, residual_world=True):
    """Brings the lights file at `path` (or a `probecut.LightsFile` or `probecut.Lights`
    from the Python package) in as one sun lamp per track, in a new collection
    of the current scene, keyed on every file frame. A file written with `--residual dome`
    also makes its residual images the world (`residual_world`, [`set_world_residual`]).
    Returns the lamp objects, brightest track (by its largest strength) first."""
    data = load(path)
    if residual_world and any((f.get("residual") or {}).get("dome") for f in data["frames"]):
        set_world_residual(path, data)
    frames = data["frames"]
    numbers = [int(f["frame"]) for f in frames]
    scene = bpy.context.scene
    collection = bpy.data.collections.new(collection_name)
    scene.collection.children.link(collection)
    prefs = bpy.context.preferences.edit
    interpolation = prefs.keyframe_new_interpolation_type
    prefs.keyframe_new_interpolation_type = "LINEAR"
    objects = []
    try:
        for track, by_frame in sorted(_tracks(frames).items()):
            lamp = bpy.data.lights.new(f"probecut {track}", type="SUN")
            lamp.use_shadow = True
            obj = bpy.data.objects.new(f"probecut {track}", lamp)
            obj["probecut_track"] = int(track)
            obj.rotation_mode = "QUATERNION"
            collection.objects.link(obj)
            animated = len(frames) > 1
            peak = 0.0
            for n in numbers:
                light = by_frame.get(n)
                if light is not None:
                    strength, colour, angle = sun_values(light)
                    peak = max(peak, strength)
                    d = blender_direction(light["direction"])
                    obj.rotation_quaternion = mathutils.Vector((0.0, 0.0, 1.0)).rotation_difference(d)
                    lamp.energy, lamp.color, lamp.angle = strength, colour, angle
                else:
                    lamp.energy = 0.0
                if animated:
                    lamp.keyframe_insert("energy", frame=n)
                    if light is not None:
                        lamp.keyframe_insert("color", frame=n)
                        lamp.keyframe_insert("angle", frame=n)
                        obj.keyframe_insert("rotation_quaternion", frame=n)
            objects.append((peak, obj))
    finally:
        prefs.keyframe_new_interpolation_type = interpolation
    if set_frame_range and len(frames) > 1:
        scene.frame_start, scene.frame_end = min(numbers), max(numbers)
    scene.frame_set(min(numbers))
    objects.sort(key=lambda p: -p[0])
    return [o for _, o in objects]


def align_world(world=None):
    """Puts a Mapping node rotating the lookup by +90° about Z in front of every
    Environment Texture of `world` (the scene's by default), so that an OpenEXR-convention
    lat-long image lands where probecut's lights do. Returns how many textures it aligned."""
    world = world or bpy.context.scene.world
    if world is None or not world.use_nodes:
        return 0
    nodes, links = world.node_tree.nodes, world.node_tree.links
    count = 0
    for tex in [n for n in nodes if n.type == "TEX_ENVIRONMENT"]:
        vector = tex.inputs["Vector"]
        mapping = vector.links[0].from_node if vector.is_linked else None
        if mapping is None or mapping.type != "MAPPING":
            mapping = nodes.new("ShaderNodeMapping")
            coords = nodes.new("ShaderNodeTexCoord")
            links.new(coords.outputs["Generated"], mapping.inputs["Vector"])
            links.new(mapping.outputs["Vector"], vector)
        mapping.vector_type = "POINT"
        mapping.inputs["Rotation"].default_value = (0.0, 0.0, math.radians(90.0))
        count += 1
    return count


def set_world_residual(path, data=None, world_name="probecut residual"):
    """Makes the scene's world the residual dome of the lights file at `path` (written by
    `extract --residual dome`): its image, or for several frames its image sequence, one
    image per scene frame (frame numbers consecutive), aligned with the lights. Returns the
    world."""
    data = data or load(path)
    frames = [f for f in data["frames"] if (f.get("residual") or {}).get("dome")]
    if not frames:
        raise ProbecutError(f"{path}: the lights file has no residual dome (extract --residual dome)")
    numbers = [int(f["frame"]) for f in frames]
    if numbers != list(range(numbers[0], numbers[0] + len(numbers))):
        raise ProbecutError(
            f"{path}: the residual frames are not consecutive ({numbers[0]}…{numbers[-1]}, "
            f"{len(numbers)} frames): Blender plays an image sequence frame by frame"
        )
    base = os.path.dirname(os.path.abspath(path))
    first = os.path.join(base, frames[0]["residual"]["dome"])
    world = set_world_probe(first, world_name=world_name)
    if len(frames) > 1:
        tex = next(n for n in world.node_tree.nodes if n.type == "TEX_ENVIRONMENT")
        tex.image.source = "SEQUENCE"
        user = tex.image_user
        user.frame_duration = len(frames)
        user.frame_start = numbers[0]
        # Blender shows image number (scene frame − frame_start + 1) + frame_offset.
        user.frame_offset = numbers[0] - 1
        user.use_auto_refresh = True
    return world


def set_world_probe(image_path, strength=1.0, world_name="probecut probe"):
    """Makes the scene's world the lat-long probe at `image_path` (an Environment Texture,
    aligned with the lights by [`align_world`]). Returns the world."""
    world = bpy.data.worlds.new(world_name)
    world.use_nodes = True
    nodes = world.node_tree.nodes
    background = next(n for n in nodes if n.type == "BACKGROUND")
    tex = nodes.new("ShaderNodeTexEnvironment")
    tex.image = bpy.data.images.load(image_path, check_existing=True)
    tex.interpolation = "Closest"
    world.node_tree.links.new(tex.outputs["Color"], background.inputs["Color"])
    background.inputs["Strength"].default_value = strength
    bpy.context.scene.world = world
    align_world(world)
    return world


try:
    from bpy_extras.io_utils import ImportHelper
except ImportError:  # pragma: no cover - bpy without its extras
    ImportHelper = object


class IMPORT_OT_probecut_lights(bpy.types.Operator, ImportHelper):
    """Import a probecut lights file as sun lamps keyed on every frame"""

    bl_idname = "import_scene.probecut_lights"
    bl_label = "Import probecut lights"
    bl_options = {"REGISTER", "UNDO"}
    filename_ext = ".json"
    filter_glob: bpy.props.StringProperty(default="*.json", options={"HIDDEN"})
    align: bpy.props.BoolProperty(
        name="Align the world",
        description="Rotate the world's Environment Textures to match the lights (+90° about Z)",
        default=True,
    )

    def execute(self, context):
        try:
            lamps = import_lights(self.filepath)
        except ProbecutError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        if self.align:
            align_world()
        self.report({"INFO"}, f"{len(lamps)} probecut lights")
        return {"FINISHED"}


def _menu(self, context):
    self.layout.operator(IMPORT_OT_probecut_lights.bl_idname, text="probecut lights (.json)")


def register():
    bpy.utils.register_class(IMPORT_OT_probecut_lights)
    bpy.types.TOPBAR_MT_file_import.append(_menu)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(_menu)
    bpy.utils.unregister_class(IMPORT_OT_probecut_lights)


if __name__ == "__main__":
    # blender -b scene.blend -P probecut_lights.py -- lights.json [probe.exr]
    import sys

    args = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    if not args:
        sys.exit("usage: blender -b -P probecut_lights.py -- lights.json [probe.exr]")
    try:
        print(f"probecut: {len(import_lights(args[0]))} lights from {args[0]}")
        if len(args) > 1:
            set_world_probe(args[1])
        else:
            align_world()
    except ProbecutError as e:
        sys.exit(f"probecut: {e}")
