"""The package's results are the command line's, byte for byte, on the shipped fixtures."""

import json

import numpy as np
import pytest

import probecut
from conftest import COURTYARD, ROOT, SUN, SUNRISE, cli_json, run_cli


@pytest.mark.parametrize(
    "inputs, kwargs, flags",
    [
        (SUN, {}, []),  # a sequence: coherent, variance split
        (SUN, {"split": "median"}, ["--split", "median"]),
        (SUN, {"coherent": False, "lights": 16}, ["--independent", "-n", "16"]),
        (SUN, {"frames": "1003-1010x2,1030"}, ["--frames", "1003-1010x2,1030"]),
        (SUN, {"max_error": 0.01}, ["--max-error", "1%"]),
        (SUN, {"min_share": 0.01, "track": True}, ["--min-share", "1%", "--track"]),
        (SUN, {"frames": "1010-1013", "warmup": 4}, ["--frames", "1010-1013", "--warmup", "4"]),
        (SUNRISE, {}, []),  # one frame: cut on its own
        (SUNRISE, {"refine": 3, "lights": 32}, ["--refine", "3", "-n", "32"]),
        (COURTYARD, {"max_error": 0.02}, ["--max-error", "2%"]),
        ([SUNRISE, COURTYARD], {"threads": 1}, ["--threads", "1"]),
    ],
)
def test_extract_writes_the_cli_file_byte_for_byte(inputs, kwargs, flags):
    names = inputs if isinstance(inputs, list) else [inputs]
    cli = run_cli("extract", *names, *flags, "-q", "-o", "-", codes=(0, 1))
    assert probecut.extract(inputs, **kwargs).to_json().encode() == cli


def test_extract_threads_do_not_change_the_result():
    one = probecut.extract(SUN, coherent=False, threads=1).to_json()
    assert probecut.extract(SUN, coherent=False, threads=2).to_json() == one


def frame_fields(record):
    """A frame record without what names its source (an array has no file)."""
    return {k: v for k, v in record.items() if k not in ("file", "frame")}


@pytest.mark.parametrize(
    "kwargs, flags",
    [
        ({}, []),
        ({"lights": 16, "split": "median"}, ["-n", "16", "--split", "median"]),
        ({"max_error": 0.01}, ["--max-error", "1%"]),
        ({"min_share": 0.005}, ["--min-share", "0.5%"]),
        ({"refine": 2}, ["--refine", "2"]),
    ],
)
def test_cut_of_read_frame_is_the_cli_cut_of_the_file(sunrise, kwargs, flags):
    cli = cli_json("extract", SUNRISE, *flags, "-q", "-o", "-")["frames"][0]
    lights = probecut.cut(sunrise, luminance=probecut.luminance_of(SUNRISE), **kwargs)
    assert frame_fields(json.loads(lights.to_json())) == frame_fields(cli)


def test_lights_arrays_are_the_records(sunrise):
    lights = probecut.cut(sunrise, lights=64)
    record = json.loads(lights.to_json())["lights"]
    assert len(lights) == 64
    assert lights.direction.shape == (64, 3) and lights.direction.dtype == np.float64
    assert lights.rgb.shape == (64, 3) and lights.uv.shape == (64, 2)
    assert lights.region.shape == (64, 4) and lights.region.dtype == np.int64
    np.testing.assert_array_equal(lights.direction, [l["direction"] for l in record])
    np.testing.assert_array_equal(lights.rgb, [l["rgb"] for l in record])
    np.testing.assert_array_equal(
        lights.region, [l["region"] for l in record]
    )
    # Σ rgb = ∫ L dΩ: the regions tile the frame.
    np.testing.assert_allclose(lights.rgb.sum(axis=0), lights.total_rgb, rtol=1e-12)
    assert lights.track is None
    assert (lights.width, lights.height, lights.frame) == (1024, 512, 0)


def test_coherent_cut_is_the_cli_default_for_a_sequence():
    shot = cli_json("extract", SUN, "-q", "-o", "-")
    coherent = probecut.CoherentCut(lights=64)
    for record in shot["frames"]:
        path = ROOT / record["file"]
        frame = probecut.read_frame(path)
        lights = coherent.cut(frame, luminance=probecut.luminance_of(path), frame_number=record["frame"])
        assert frame_fields(json.loads(lights.to_json())) == frame_fields(record)
        assert lights.frame == record["frame"]


def test_coherent_cut_under_a_budget_is_the_cli_cut():
    shot = cli_json("extract", SUN, "--max-error", "1%", "--min-share", "0.5%", "-q", "-o", "-")
    coherent = probecut.CoherentCut(max_error=0.01, min_share=0.005)
    for record in shot["frames"]:
        lights = coherent.cut(probecut.read_frame(ROOT / record["file"]))
        assert frame_fields(json.loads(lights.to_json())) == frame_fields(record)


def test_an_openimageio_array_cuts_as_the_file():
    oiio = pytest.importorskip("OpenImageIO")
    pixels = oiio.ImageBuf(SUNRISE).get_pixels(oiio.FLOAT)
    assert pixels.shape == (512, 1024, 3)
    from_oiio = probecut.cut(pixels, lights=64)
    from_file = cli_json("extract", SUNRISE, "-q", "-o", "-")["frames"][0]
    # OpenImageIO decodes this DWAB file with OpenEXR's own decoder, whose samples differ
    # from the exr crate's by a few ulps at most (shared/NOTES.md); the cut must agree.
    ours = json.loads(from_oiio.to_json())
    assert len(ours["lights"]) == len(from_file["lights"]) == 64
    d_ours = np.array([l["direction"] for l in ours["lights"]])
    d_cli = np.array([l["direction"] for l in from_file["lights"]])
    angles = np.degrees(np.arccos(np.clip((d_ours * d_cli).sum(axis=1), -1, 1)))
    assert angles.max() < 0.05, angles.max()
    np.testing.assert_allclose(ours["total_rgb"], from_file["total_rgb"], rtol=1e-5)


def test_an_openimageio_array_of_a_lossless_file_cuts_to_the_files_lights(tmp_path):
    oiio = pytest.importorskip("OpenImageIO")
    # A float ZIP file written by OpenImageIO from the probe: both decoders are lossless.
    path = str(tmp_path / "sunrise_zip.exr")
    spec = oiio.ImageSpec(1024, 512, 3, oiio.FLOAT)
    spec.attribute("compression", "zip")
    out = oiio.ImageOutput.create(path)
    out.open(path, spec)
    out.write_image(probecut.read_frame(SUNRISE))
    out.close()
    pixels = oiio.ImageBuf(path).get_pixels(oiio.FLOAT)
    from_file = cli_json("extract", path, "-q", "-o", "-")["frames"][0]
    ours = json.loads(probecut.cut(pixels, luminance=probecut.luminance_of(path)).to_json())
    assert frame_fields(ours) == frame_fields(from_file)


def test_load_track_and_usda_are_the_cli_files(tmp_path):
    untracked = tmp_path / "shot.json"
    run_cli("extract", SUN, "-q", "-o", str(untracked))
    file = probecut.load(untracked)
    assert file.to_json().encode() == untracked.read_bytes()
    tracked = probecut.track(file, gate=10.0)
    cli = run_cli("track", str(untracked), "--gate", "10", "-o", "-")
    assert tracked.to_json().encode() == cli
    assert tracked.tracked and not file.tracked
    usda = tmp_path / "t.usda"
    run_cli("extract", SUN, "--track", "-q", "-o", str(usda))
    assert probecut.extract(SUN, track=True).to_usda(fps=24) == usda.read_text()
    saved = tmp_path / "saved.usda"
    probecut.extract(SUN, track=True).save(saved)
    assert saved.read_bytes() == usda.read_bytes()
    with pytest.raises(probecut.OutputError, match="track ids"):
        file.to_usda()


def test_report_is_the_cli_report():
    tracked = probecut.extract(SUN, track=True)
    path = ROOT / "target" / "py-report-shot.json"
    path.write_text(tracked.to_json())
    cli = cli_json("report", str(path), "--frames", SUN, "-q", "-o", "-")
    ours = probecut.report(tracked, frames=SUN, name=str(path))
    assert ours == cli
    assert ours["settings"]["exact"] and ours["summary"]["diffuse_excess_flicker"] is not None
    assert probecut.report(tracked)["settings"]["exact"] is False


def test_failed_and_missing_frames_are_listed(tmp_path):
    for n in (1, 2):
        (tmp_path / f"p.{n:04d}.exr").write_bytes((ROOT / "sequences/sun/sun.1001.exr").read_bytes())
    (tmp_path / "p.0003.exr").write_bytes(b"not an image")
    shot = probecut.extract(str(tmp_path / "p.####.exr"), frames="1-5")
    assert len(shot) == 2
    assert [f["frame"] for f in shot.failed] == [3]
    assert "p.0003.exr" in shot.failed[0]["error"]
    assert shot.missing == {"count": 2, "first": [4, 5]}
    assert shot.settings["coherent"] is True and shot.settings["lights"] == 64


def test_what_the_cli_says_on_stderr_is_a_warning(tmp_path):
    for n in (1, 2, 4):
        (tmp_path / f"p.{n:04d}.exr").write_bytes((ROOT / "sequences/sun/sun.1001.exr").read_bytes())
    with pytest.warns(UserWarning, match=r"gaps: 1 frame \(3\)"):
        probecut.extract(str(tmp_path / "p.####.exr"))
    with pytest.warns(UserWarning, match="no frame before 1"):
        probecut.extract(str(tmp_path / "p.####.exr"), frames="1-2", warmup=3)
    with pytest.warns(UserWarning, match="miss max_error"):
        probecut.extract(SUNRISE, max_error=0.0001, max_lights=4)
