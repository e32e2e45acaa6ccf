//! The frame readers against files written (and decoded) by OpenImageIO, and every bad
//! input giving a clear error instead of a panic.

mod common;

use common::fixture;
use probecut::io::frame::{read_frame, ReadOptions};
use probecut::probe::Probe;
use probecut::Error;

/// A raw little-endian float32 H×W×3 array written by the fixture script.
fn raw(rel: &str) -> Vec<[f32; 3]> {
    let bytes = std::fs::read(fixture(rel)).unwrap();
    bytes
        .chunks_exact(12)
        .map(|c| {
            let f = |i: usize| f32::from_le_bytes([c[i], c[i + 1], c[i + 2], c[i + 3]]);
            [f(0), f(4), f(8)]
        })
        .collect()
}

fn read(rel: &str) -> Probe {
    read_frame(&fixture(rel), &ReadOptions::default()).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// Largest |a − b| / max(|b|, floor) over all samples.
fn worst_relative(a: &[[f32; 3]], b: &[[f32; 3]], floor: f32) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .flat_map(|(p, q)| (0..3).map(move |c| (p[c] - q[c]).abs() / q[c].abs().max(floor)))
        .fold(0.0, f32::max)
}

#[test]
fn lossless_codecs_decode_bit_exact() {
    let half = raw("codecs/source.f32");
    for name in [
        "half_none",
        "half_rle",
        "half_zips",
        "half_zip",
        "half_piz",
        "half_pxr24",
        "tiled_zip",
        "tiled_piz",
        "rgba_zip",
    ] {
        let p = read(&format!("codecs/{name}.exr"));
        assert_eq!((p.width(), p.height()), (128, 64), "{name}");
        assert!(
            p.rgb() == half,
            "{name}: differs from the half source OpenImageIO wrote"
        );
    }
    let float = raw("codecs/source_float.f32");
    assert!(read("codecs/float_zip.exr").rgb() == float, "float_zip");
}

#[test]
fn lossy_codecs_match_openimageio_within_codec_tolerance() {
    // The decoders implement the same deterministic codecs: B44 and PXR24 must agree with
    // OpenEXR (through OpenImageIO) exactly. DWA's inverse DCT is done in a different
    // order by the exr crate; ../shared/NOTES.md measured its worst at 0.85% on a sharp
    // 4000-valued edge, so we allow 1% of max(|value|, 1) per sample, and 1e-5 on the
    // frame's total energy.
    for name in ["half_b44", "half_b44a", "float_pxr24"] {
        let p = read(&format!("codecs/{name}.exr"));
        assert!(
            p.rgb() == raw(&format!("codecs/{name}.oiio.f32")),
            "{name}: differs from OpenImageIO's decode"
        );
    }
    for name in ["half_dwaa", "half_dwab"] {
        let p = read(&format!("codecs/{name}.exr"));
        let reference = Probe::new(128, 64, raw(&format!("codecs/{name}.oiio.f32"))).unwrap();
        let worst = worst_relative(p.rgb(), reference.rgb(), 1.0);
        let total = common::rel3(p.total_rgb(), reference.total_rgb());
        eprintln!("{name}: worst sample {worst:e}, total energy {total:e}");
        assert!(worst <= 0.01, "{name}: worst sample off by {worst}");
        assert!(total <= 1e-5, "{name}: total energy off by {total}");
    }
}

#[test]
fn radiance_hdr_matches_openimageio() {
    // RGBE keeps 8 mantissa bits per channel and the image crate decodes without the +0.5
    // offset OpenEXR's tools add: up to one mantissa step, 1/128 of the pixel's largest
    // channel (smaller channels share its exponent, so compare against that).
    let p = read("codecs/radiance.hdr");
    let reference = raw("codecs/radiance.oiio.f32");
    assert_eq!((p.width(), p.height()), (128, 64));
    for (a, b) in p.rgb().iter().zip(&reference) {
        let scale = b.iter().cloned().fold(0.0, f32::max).max(1e-6);
        for c in 0..3 {
            assert!((a[c] - b[c]).abs() <= scale / 128.0, "{a:?} vs {b:?}");
        }
    }
}

#[test]
fn layers_are_chosen_by_name() {
    let plain = read("codecs/layers.exr");
    assert!(
        plain.rgb() == raw("codecs/source.f32"),
        "default reads R, G, B"
    );
    let opts = ReadOptions {
        layer: Some("diffuse".into()),
        ..Default::default()
    };
    let diffuse = read_frame(&fixture("codecs/layers.exr"), &opts).unwrap();
    let doubled: Vec<[f32; 3]> = plain.rgb().iter().map(|p| p.map(|c| 2.0 * c)).collect();
    assert!(
        diffuse.rgb() == doubled,
        "--layer diffuse reads diffuse.R/G/B"
    );
    let opts = ReadOptions {
        layer: Some("specular".into()),
        ..Default::default()
    };
    let err = read_frame(&fixture("codecs/layers.exr"), &opts).unwrap_err();
    assert!(matches!(err, Error::NoLayer { .. }), "{err}");
    assert!(
        err.to_string().contains("diffuse.R"),
        "the error lists what the file has: {err}"
    );
}

#[test]
fn real_probes_read_with_their_codec_negatives() {
    for rel in ["probes/courtyard.exr", "probes/sunrise.exr"] {
        let mut p = read(rel);
        assert_eq!((p.width(), p.height()), (1024, 512));
        let counts = p.sanitize(probecut::probe::NonFinite::Error).unwrap();
        assert!(
            counts.negative > 0,
            "{rel}: DWAB leaves small negative pixels"
        );
    }
    let sunrise = read("probes/sunrise.exr");
    let peak = sunrise.rgb().iter().flatten().cloned().fold(0.0, f32::max);
    assert!(peak > 30000.0, "sunrise has a sun near 35000, got {peak}");
}

#[test]
fn bad_inputs_give_clear_errors() {
    let cases: [(&str, &str); 8] = [
        ("hard/corrupt.exr", "cannot decode OpenEXR"),
        ("hard/truncated.exr", "cannot decode OpenEXR"),
        ("hard/not_an_image.exr", "not an OpenEXR or Radiance"),
        ("hard/wrong_aspect.exr", "not a lat-long probe"),
        ("hard/huge_header.exr", "more than the limit of"),
        ("hard/does_not_exist.exr", "no such file"),
        ("codecs/source.f32", "not an OpenEXR or Radiance"),
        ("hard", "is a directory, not a regular file"),
    ];
    // A decoder's failure keeps the decoder's own error as its source.
    let corrupt = read_frame(&fixture("hard/corrupt.exr"), &ReadOptions::default()).unwrap_err();
    assert!(std::error::Error::source(&corrupt).is_some(), "{corrupt}");
    for (rel, want) in cases {
        let err = read_frame(&fixture(rel), &ReadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(err.contains(want), "{rel}: {err:?} should say {want:?}");
        assert!(
            err.contains(&*fixture(rel).display().to_string()),
            "{rel}: the error names the file: {err}"
        );
    }
}

#[test]
fn max_pixels_is_checked_before_decoding() {
    let opts = ReadOptions {
        max_pixels: 128 * 64 - 1,
        ..Default::default()
    };
    for rel in ["codecs/half_zip.exr", "codecs/radiance.hdr"] {
        let err = read_frame(&fixture(rel), &opts).unwrap_err();
        assert!(
            matches!(
                err,
                Error::TooLarge {
                    width: 128,
                    height: 64,
                    ..
                }
            ),
            "{rel}: {err}"
        );
    }
}

#[test]
fn random_corruption_never_panics() {
    // Deterministic xorshift: flip bytes of a good file in 300 ways; each read must return
    // (Ok or Err), never panic, and never allocate past the size guard.
    let good = std::fs::read(fixture("codecs/half_piz.exr")).unwrap();
    let hdr = std::fs::read(fixture("codecs/radiance.hdr")).unwrap();
    let dir = common::tempdir::TempDir::new();
    let mut state = 0x9E3779B97F4A7C15u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let opts = ReadOptions {
        max_pixels: 1 << 22,
        ..Default::default()
    };
    for i in 0..300 {
        let (src, ext) = if i % 3 == 0 {
            (&hdr, "hdr")
        } else {
            (&good, "exr")
        };
        let mut bytes = src.clone();
        let flips = 1 + next() % 8;
        for _ in 0..flips {
            let at = (next() as usize) % bytes.len();
            bytes[at] = next() as u8;
        }
        if i % 5 == 0 {
            bytes.truncate((next() as usize) % bytes.len());
        }
        let path = dir.path().join(format!("c{i}.{ext}"));
        std::fs::write(&path, &bytes).unwrap();
        let _ = read_frame(&path, &opts);
    }
}

/// The library's errors name the problem and the setting that would change it, not a flag;
/// the command line adds its flag.
#[test]
fn library_errors_name_the_setting_and_the_cli_its_flag() {
    use probecut::error::Remedy;
    let path = fixture("hard/huge_header.exr");
    let err = read_frame(&path, &ReadOptions::default()).unwrap_err();
    assert_eq!(err.remedy(), Some(Remedy::PixelLimit), "{err}");
    assert!(!err.to_string().contains("--"), "no flag in {err}");
    let o = common::probecut(&["extract", &path.display().to_string(), "-o", "-"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains(&err.to_string()), "{stderr}");
    assert!(stderr.contains("raise --max-pixels"), "{stderr}");
}

/// A frame read from its bytes in memory, or from a stream, is the frame read from its
/// file; a broken one gives the same error, under the name it was given.
#[test]
fn frames_read_from_bytes_and_streams_equal_their_files() {
    use probecut::io::frame::{read_frame_from_bytes, read_frame_from_reader};
    let options = ReadOptions::default();
    let layered = ReadOptions {
        layer: Some("diffuse".into()),
        ..ReadOptions::default()
    };
    let angular = ReadOptions {
        mapping: Some(probecut::mapping::Mapping::Angular),
        ..ReadOptions::default()
    };
    for (rel, options) in [
        ("codecs/half_piz.exr", &options),
        ("codecs/tiled_zip.exr", &options),
        ("codecs/half_dwab.exr", &options),
        ("codecs/radiance.hdr", &options),
        ("codecs/layers.exr", &layered),
        ("interchange/angular_courtyard.exr", &angular),
    ] {
        let path = fixture(rel);
        if !path.exists() {
            panic!("fixture {rel} is missing");
        }
        let bytes = std::fs::read(&path).unwrap();
        let from_file = read_frame(&path, options).unwrap();
        let name = std::path::Path::new("memory.exr");
        assert_eq!(
            read_frame_from_bytes(name, &bytes, options).unwrap(),
            from_file,
            "{rel}"
        );
        let stream = std::io::Cursor::new(bytes.clone());
        assert_eq!(
            read_frame_from_reader(name, stream, options).unwrap(),
            from_file,
            "{rel}"
        );
        // Cut off: the file's error, with the given name.
        let cut = &bytes[..bytes.len() / 2];
        let e = read_frame_from_bytes(name, cut, options)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("memory.exr: "), "{rel}: {e}");
    }
    // A stream longer than the memory budget is refused before it is held.
    let tight = ReadOptions {
        max_memory: 1000,
        ..ReadOptions::default()
    };
    let long = std::io::Read::take(std::io::repeat(0), 1 << 20);
    let e = read_frame_from_reader("pipe".as_ref(), long, &tight).unwrap_err();
    assert!(e.to_string().contains("memory budget"), "{e}");
}

/// A file without R, G and B channels (here luminance Y alone) is refused from its header
/// (before any pixel is decoded), naming what the file has, not with the decoder's text.
#[test]
fn a_file_without_rgb_channels_is_refused_from_its_header() {
    use exr::prelude::{Image, SpecificChannels, WritableImage};
    let dir = common::tempdir::TempDir::new();
    let path = dir.path().join("luminance.exr");
    let pixels = SpecificChannels::build()
        .with_channel("Y")
        .with_pixel_fn(|_| (1.0f32,));
    Image::from_channels((8, 4), pixels)
        .write()
        .to_file(&path)
        .unwrap();
    let err = read_frame(&path, &ReadOptions::default()).unwrap_err();
    assert!(matches!(err, Error::NoLayer { .. }), "{err}");
    let text = err.to_string();
    assert!(
        text.contains("luminance.exr") && text.contains("found: Y"),
        "{text}"
    );
}
