"""probecut: median-cut point lights for HDR light-probe sequences, stable over time.

Frames are lat-long numpy arrays (height, width, 3 or 4; width = 2 × height) of radiance
in OpenEXR's lat-long convention: the image centre is +Z, u = 0.25 is +X, the top row +Y.
A light's ``rgb`` is the radiance × solid angle of its region, so the diffuse irradiance of
a light set is E(n) = Σ rgb · max(0, n · d).

>>> import probecut
>>> frame = probecut.read_frame("sequences/probes/sunrise.exr")
>>> lights = probecut.cut(frame, lights=64)            # the variance split
>>> lights.direction.shape, lights.rgb.shape
((64, 3), (64, 3))

A shot, cut coherently so the lights move with the lighting:

>>> coherent = probecut.CoherentCut(lights=64)
>>> cuts = [coherent.cut(f) for f in frames]

or from files, exactly as ``probecut extract`` cuts them:

>>> shot = probecut.extract("sequences/sun/sun.####.exr", lights=64, track=True)
>>> shot.save("lights.usda")
>>> probecut.report(shot, frames="sequences/sun/sun.####.exr")["summary"]
"""

from ._probecut import (
    BudgetError,
    CoherentCut,
    Error,
    InputError,
    Lights,
    LightsFile,
    OutputError,
    SettingsError,
    UnsupportedError,
    __version__,
    cut,
    extract,
    load,
    luminance_of,
    read_frame,
    report,
    track,
)

__all__ = [
    "BudgetError",
    "CoherentCut",
    "Error",
    "InputError",
    "Lights",
    "LightsFile",
    "OutputError",
    "SettingsError",
    "UnsupportedError",
    "__version__",
    "cut",
    "extract",
    "load",
    "luminance_of",
    "read_frame",
    "report",
    "track",
]
