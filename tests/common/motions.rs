//! Study sequences shared by the tests and `examples/rotation_study.rs`.

use probecut::probe::Probe;

/// The sun fixture's sky (frame 1001 with each sun pixel replaced by the sky 4 rows above
/// it) under an antialiased sun disc of radius 1.6 px (the fixture sun's radiance, times
/// each pixel's covered area, 8×8 samples) whose centre moves 0.1 px (0.14°) per frame:
/// the slow sun.
pub fn slow_sun(fixture: &Probe, f: i64) -> Probe {
    let mut p = fixture.clone();
    for y in 0..p.height {
        for x in 0..p.width {
            if fixture.at(x, y)[0] > 100.0 {
                *p.at_mut(x, y) = fixture.at(x, y - 4);
            }
        }
    }
    let (cx, cy, radius) = (100.5 + 0.1 * f as f64, 43.5, 1.6);
    let sun = [4000.0f32, 3600.0, 3000.0];
    for y in 40..48 {
        for x in 95..110 {
            let mut inside = 0;
            for j in 0..8 {
                for i in 0..8 {
                    let (sx, sy) = (
                        x as f64 + (i as f64 + 0.5) / 8.0,
                        y as f64 + (j as f64 + 0.5) / 8.0,
                    );
                    if (sx - cx).powi(2) + (sy - cy).powi(2) <= radius * radius {
                        inside += 1;
                    }
                }
            }
            let c = inside as f32 / 64.0;
            let sky = p.at(x, y);
            *p.at_mut(x, y) = [0, 1, 2].map(|k| sky[k] * (1.0 - c) + sun[k] * c);
        }
    }
    p
}
