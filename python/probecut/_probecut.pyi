"""Types of probecut's native module (re-exported by ``probecut``)."""

import os
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

__version__: str

Split = Literal["variance", "median"]
Place = Literal["centroid", "center"]
Mapping = Literal["latlong", "angular", "mirrorball"]
NonFinite = Literal["error", "zero"]
PathLike = str | os.PathLike[str]
Inputs = PathLike | Sequence[PathLike]
Frame = npt.NDArray[np.float16] | npt.NDArray[np.float32] | npt.NDArray[np.float64]

class Error(Exception):
    """Every error probecut raises: the library's message (file, frame and cause)."""

class InputError(Error):
    """A file or array that cannot be read or cut."""

class UnsupportedError(InputError):
    """A file probecut does not read (not OpenEXR or .hdr, a cube map)."""

class BudgetError(Error):
    """A limit was reached: pixels, memory, or lights too crowded to track."""

class SettingsError(Error):
    """Settings out of range, or that cannot go together."""

class OutputError(Error):
    """An output that cannot be written."""

class Lights:
    """One frame's lights, one row per light, and what the cut saw of the frame."""

    @property
    def direction(self) -> npt.NDArray[np.float64]:
        """N×3 unit vectors towards the lights."""
    @property
    def rgb(self) -> npt.NDArray[np.float64]:
        """N×3: Σ L·dΩ over each light's region."""
    @property
    def uv(self) -> npt.NDArray[np.float64]:
        """N×2 lat-long positions of the directions."""
    @property
    def region(self) -> npt.NDArray[np.int64]:
        """N×4 pixel rectangles (x0, y0, x1, y1), half-open."""
    @property
    def spread_degrees(self) -> npt.NDArray[np.float64]:
        """N angular diameters of the lights' lobes (degrees)."""
    @property
    def track(self) -> npt.NDArray[np.uint64] | None:
        """N track ids once tracked, else None."""
    @property
    def frame(self) -> int: ...
    @property
    def file(self) -> str: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def total_rgb(self) -> tuple[float, float, float]:
        """∫ L dΩ of the frame per channel (the lights' Σ rgb)."""
    @property
    def negative_pixels(self) -> int: ...
    @property
    def nonfinite_pixels(self) -> int: ...
    @property
    def energetic_pixels(self) -> int: ...
    @property
    def zero_energy(self) -> bool: ...
    @property
    def error_estimate(self) -> float | None:
        """With max_error: the estimated diffuse RMS error (a fraction)."""
    @property
    def luminance(self) -> tuple[float, float, float]:
        """The weights of Y = w·rgb the cut decided by."""
    def to_json(self) -> str:
        """This frame's record as the lights file writes it."""
    def __len__(self) -> int: ...

class LightsFile:
    """A lights file: every frame's lights, settings, failed and missing frames."""

    @property
    def frames(self) -> list[Lights]: ...
    @property
    def failed(self) -> list[dict[str, Any]]:
        """Frames that could not be cut: frame, file, error."""
    @property
    def missing(self) -> dict[str, Any]:
        """Frames a frame list named that have no file: count, first."""
    @property
    def settings(self) -> dict[str, Any]: ...
    @property
    def tracked(self) -> bool: ...
    def to_json(self) -> str:
        """The file `probecut extract -o lights.json` writes, byte for byte."""
    def to_csv(self) -> str: ...
    def to_usda(self, fps: float = 24.0) -> str:
        """A USD text layer (one UsdLux DistantLight per track)."""
    def save(self, path: PathLike, fps: float = 24.0) -> None:
        """Writes atomically, in the format the extension names (.json, .csv, .usda)."""
    def __len__(self) -> int: ...

class CoherentCut:
    """The temporally coherent cut of a shot, fed its frames in order."""

    def __init__(
        self,
        lights: int = 64,
        split: Split = "variance",
        max_error: float | None = None,
        min_share: float | None = None,
        *,
        max_lights: int = 1024,
        nonfinite: NonFinite = "error",
    ) -> None: ...
    def cut(
        self,
        frame: Frame,
        luminance: tuple[float, float, float] | None = None,
        frame_number: int | None = None,
    ) -> Lights: ...

def read_frame(
    path: PathLike,
    mapping: Mapping | None = None,
    layer: str | None = None,
    yaw: float = 0.0,
) -> npt.NDArray[np.float32]:
    """A probe file as the H×W×3 float32 lat-long frame probecut cuts."""

def luminance_of(path: PathLike) -> tuple[float, float, float]:
    """The luminance weights a file's chromaticities give (else the paper's)."""

def cut(
    frame: Frame,
    lights: int = 64,
    split: Split = "variance",
    refine: int = 0,
    max_error: float | None = None,
    min_share: float | None = None,
    luminance: tuple[float, float, float] | None = None,
    *,
    max_lights: int = 1024,
    place: Place = "centroid",
    nonfinite: NonFinite = "error",
    frame_number: int = 0,
) -> Lights:
    """One frame cut into lights, as `probecut extract` cuts a single frame."""

def extract(
    inputs: Inputs,
    frames: str | None = None,
    *,
    lights: int = 64,
    split: Split = "variance",
    place: Place = "centroid",
    refine: int = 0,
    max_error: float | None = None,
    max_lights: int = 1024,
    min_share: float | None = None,
    coherent: bool | None = None,
    warmup: int = 0,
    mapping: Mapping | None = None,
    layer: str | None = None,
    yaw: float = 0.0,
    luminance: tuple[float, float, float] | None = None,
    nonfinite: NonFinite = "error",
    max_pixels: int = 1 << 28,
    max_memory: int | None = None,
    threads: int | None = None,
    track: bool = False,
) -> LightsFile:
    """Every frame of a sequence cut as `probecut extract` does, in parallel."""

def load(path: PathLike) -> LightsFile:
    """A lights file written by probecut."""

def track(
    lights_file: LightsFile, gate: float | None = None, energy_weight: float = 0.25
) -> LightsFile:
    """A copy of the file with every light given a track id."""

def report(
    lights_file: LightsFile,
    frames: Inputs | None = None,
    *,
    nonfinite: NonFinite = "error",
    name: str = "<lights>",
) -> dict[str, Any]:
    """The stability report (report.json's contents) as a dict."""
