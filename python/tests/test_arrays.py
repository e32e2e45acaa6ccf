"""Any float array of a lat-long frame is accepted; a wrong one raises the library's error."""

import json
import threading
import time

import numpy as np
import pytest

import probecut


def same_lights(a, b):
    strip = lambda l: {k: v for k, v in json.loads(l.to_json()).items()}
    assert strip(a) == strip(b)


def test_float16_float64_rgba_and_strided_arrays_cut_as_float32(sunrise):
    reference = probecut.cut(sunrise, lights=32)
    # float64 holds every float32 exactly.
    same_lights(probecut.cut(sunrise.astype(np.float64), lights=32), reference)
    # RGBA: alpha is dropped.
    rgba = np.concatenate([sunrise, np.ones(sunrise.shape[:2] + (1,), np.float32)], axis=2)
    same_lights(probecut.cut(rgba, lights=32), reference)
    # Not contiguous: RGB out of a wider buffer, and a Fortran-ordered copy.
    wide = np.zeros(sunrise.shape[:2] + (5,), np.float32)
    wide[..., 1:4] = sunrise
    view = wide[..., 1:4]
    assert not view.flags.c_contiguous
    same_lights(probecut.cut(view, lights=32), reference)
    same_lights(probecut.cut(np.asfortranarray(sunrise), lights=32), reference)
    # float16: the same as the float16 values widened to float32.
    half = sunrise.astype(np.float16)
    same_lights(probecut.cut(half, lights=32), probecut.cut(half.astype(np.float32), lights=32))
    # The caller's array is not changed (negatives stay for the caller to see).
    negative = sunrise.copy()
    negative[0, 0] = -1.0
    probecut.cut(negative, lights=4)
    assert negative[0, 0, 0] == -1.0


@pytest.mark.parametrize(
    "array, message",
    [
        (np.zeros((8, 16), np.float32), "shape"),
        (np.zeros((8, 16, 2), np.float32), "shape"),
        (np.zeros((8, 8, 3), np.float32), "not a lat-long probe"),
        (np.zeros((0, 0, 3), np.float32), "not a lat-long probe"),
        (np.zeros((8, 16, 3), np.int32), "dtype int32"),
        (np.zeros((8, 16, 3), np.complex64), "dtype complex64"),
    ],
)
def test_a_wrong_array_raises_an_input_error(array, message):
    with pytest.raises(probecut.InputError, match=message):
        probecut.cut(array)


def test_a_list_is_not_a_frame():
    with pytest.raises(probecut.InputError, match="numpy array"):
        probecut.cut([[[1.0, 1.0, 1.0]] * 2])


def test_nan_pixels_are_refused_or_black(sunrise):
    bad = sunrise.copy()
    bad[10, 20] = np.nan
    bad[30, 40, 1] = np.inf
    with pytest.raises(probecut.InputError, match="2 pixels are NaN or infinite"):
        probecut.cut(bad)
    with pytest.raises(probecut.InputError, match="NaN"):
        probecut.CoherentCut().cut(bad)
    lights = probecut.cut(bad, nonfinite="zero")
    assert lights.nonfinite_pixels == 2 and len(lights) == 64


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"lights": 0}, "light count 0"),
        ({"split": "mean"}, 'split "mean"'),
        ({"place": "middle"}, 'place "middle"'),
        ({"max_error": -1.0}, "error bound"),
        ({"min_share": 2.0}, "share"),
        ({"nonfinite": "skip"}, 'nonfinite "skip"'),
        ({"luminance": (0.0, 0.0, 0.0)}, "luminance"),
    ],
)
def test_bad_settings_raise_a_settings_error(sunrise, kwargs, message):
    with pytest.raises(probecut.SettingsError, match=message):
        probecut.cut(sunrise, **kwargs)


def test_files_raise_errors_that_name_them(tmp_path):
    with pytest.raises(probecut.InputError, match="nowhere.exr: no such file"):
        probecut.read_frame(tmp_path / "nowhere.exr")
    junk = tmp_path / "junk.exr"
    junk.write_bytes(b"hello, not an image")
    with pytest.raises(probecut.UnsupportedError, match="junk.exr: not an OpenEXR"):
        probecut.read_frame(junk)
    assert issubclass(probecut.UnsupportedError, probecut.InputError)
    assert issubclass(probecut.InputError, probecut.Error)
    from conftest import ROOT, SUNRISE

    with pytest.raises(probecut.InputError, match="truncated.exr"):
        probecut.read_frame(ROOT / "sequences/hard/truncated.exr")
    with pytest.raises(probecut.BudgetError, match="more than the limit"):
        probecut.extract(SUNRISE, max_pixels=1000)
    with pytest.raises(probecut.SettingsError, match="coherent"):
        probecut.extract(SUNRISE, coherent=True, refine=2)
    with pytest.raises(probecut.InputError, match="not a probecut lights file|lights file"):
        probecut.load(junk)
    with pytest.raises(probecut.SettingsError, match='mapping "cube"'):
        probecut.read_frame(SUNRISE, mapping="cube")


def test_two_python_threads_cut_as_one_after_the_other(sunrise):
    frames = [sunrise, np.roll(sunrise, 100, axis=1)]
    alone = [probecut.cut(f, lights=64).to_json() for f in frames]
    results = [None, None]

    def work(i):
        results[i] = probecut.cut(frames[i], lights=64).to_json()

    threads = [threading.Thread(target=work, args=(i,)) for i in (0, 1)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert results == alone
    # Two threads feeding one coherent cut take turns, and crash nothing.
    coherent = probecut.CoherentCut(lights=16)
    threads = [threading.Thread(target=coherent.cut, args=(f,)) for f in frames]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert "2 frames cut" in repr(coherent)


def test_the_gil_is_released_while_a_frame_is_cut(sunrise):
    big = np.repeat(np.repeat(sunrise, 2, axis=0), 2, axis=1)  # 2048×1024
    ticks = []
    done = threading.Event()

    def tick():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    ticker = threading.Thread(target=tick)
    ticker.start()
    time.sleep(0.01)
    start = time.perf_counter()
    probecut.cut(big, lights=256, refine=1)
    end = time.perf_counter()
    done.set()
    ticker.join()
    # A cut that held the GIL would leave the ticker no turn between start and end.
    during = [t for t in ticks if start < t < end]
    assert len(during) >= 2, (len(during), end - start)
