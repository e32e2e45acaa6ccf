//! A temporally coherent median cut, for sequences: every frame is cut with the same tree
//! (the same sequence of ⌊k/2⌋/k splits, which depends on N only), each node keeps the
//! previous frame's split axis unless the other side has become clearly longer
//! (hysteresis) and its split position while the energy balance stays within a dead band,
//! the seam turns with the lighting, and splits fall at sub-pixel positions, so that
//! lights move and change continuously with the lighting instead of jumping a pixel or a
//! subtree at a time.
//!
//! Sub-pixel positions are exact: the summed-area table of a piecewise-constant image is
//! bilinear between its entries, so the energy of a region with fractional bounds, and the
//! position that gives a part a target energy, follow from it without approximation.
//! A region's light integrates its pixels weighted by how much of each the region covers;
//! coverages of neighbouring regions sum to one, so the lights still sum to ∫ L dΩ.
//!
//! Two split rules share the tree. With energy balance (the median cut's rule, what
//! `--coherent` uses) a node owed k lights puts ⌊k/2⌋/k of its energy in its first part.
//! `--coherent --split variance` uses the kept greedy variance tree of [`super::greedy`]
//! instead; given moment tables, [`coherent_regions`] still offers the earlier spread
//! balance, measured less accurate (docs/stability.md): a node splits where the parts'
//! spread per light owed is equal, I_a/k_a = I_b/k_b, with I the energy-weighted squared distance from
//! the part's centroid as in [`super::variance`]: a part with a compact sun needs few
//! lights however bright it is, and I_a grows while I_b shrinks along s, so the position
//! is unique and moves continuously.
//!
//! Before the tree, a frame's compact sources are cut out ([`sources`]): every pixel that
//! holds about a light's share E/N of the energy or more becomes a light of its own, so a
//! small sun moves as its pixels do while the rest of the frame, cut without it, holds
//! still; its weight ramps with its energy and the slots it takes keep their count with
//! hysteresis, so nothing jumps.
//!
//! Unlike the per-frame cut, a region may hold a fraction of a pixel, so a pixel just
//! below the source threshold can be shared by two lights at (almost) one direction, and
//! a region of a dark frame part may hold no energy: such lights are dropped, as are
//! source slots held in reserve with no pixel in them.

mod frac;
mod place;
mod seam;
mod sources;
mod tree;

pub use frac::*;
pub use place::*;
pub use seam::*;
pub use sources::*;
pub use tree::*;

use super::median::Axis;
use super::sat::EnergyTable;
use super::variance::MomentTable;
use super::Light;
use super::{variance, FrameCut, Split, Workspace};
use crate::probe::Probe;
use crate::sphere::{self, PixelAngles};
use glam::DVec3;
use std::f64::consts::PI;

/// A region with fractional pixel bounds [x0, x1) × [y0, y1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FracRegion {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

/// What the next frame's cut starts from: the split axis of every internal node, keyed by
/// the node's path from the root (depth, and one bit per level: 0 = first part, 1 =
/// second); the seam; and the frame's low azimuthal harmonics, to tell how far the next
/// frame has turned.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CutTree {
    pub lights: usize,
    pub axes: std::collections::BTreeMap<(u32, u128), Axis>,
    /// Each internal node's split position: a row for [`Axis::Y`], a column counted from
    /// the seam for [`Axis::X`].
    pub positions: std::collections::BTreeMap<(u32, u128), f64>,
    /// Where the cut's root begins, in columns from the frame's left edge, in [0, W).
    pub seam: f64,
    /// Per band of rows, the first [`HARMONICS`] Fourier coefficients of the frame's
    /// column energies.
    pub harmonics: Vec<Vec<(f64, f64)>>,
    pub width: usize,
    /// How many pixels were cut out as compact sources (see [`sources`]); the tree's own
    /// `lights` are the rest.
    pub sources: usize,
    /// The kept greedy variance tree, for `--split variance` ([`super::greedy`]).
    pub greedy: Option<super::greedy::GreedyTree>,
}

/// The temporally coherent cut of a sequence: one per sequence (or per shot), fed its
/// frames in order. Each frame is cut with the previous frame's tree, so lights move and
/// change continuously with the lighting (see the module's documentation).
#[derive(Debug, Clone)]
pub struct CoherentCut {
    lights: usize,
    split: Split,
    workspace: Workspace,
    tree: Option<CutTree>,
}

impl CoherentCut {
    /// A cut of `lights` lights with the split rule `split`, with no history yet.
    #[must_use]
    pub fn new(lights: usize, split: Split) -> Self {
        CoherentCut {
            lights,
            split,
            workspace: Workspace::default(),
            tree: None,
        }
    }

    /// Cuts the next frame (a sanitised probe) following the previous frame's tree, and
    /// keeps this frame's tree for the next. A frame without energy gives no lights and
    /// leaves the history as it was.
    pub fn cut(&mut self, probe: &Probe) -> FrameCut {
        let table = self.workspace.table.get_or_insert_with(Default::default);
        table.rebuild(probe);
        let (cut, tree) = cut_tabled(
            &mut self.workspace,
            probe,
            self.lights,
            self.split,
            self.tree.as_ref(),
        );
        if !cut.lights.is_empty() {
            self.tree = Some(tree);
        }
        cut
    }

    /// A cut that goes on from a frame's tree (kept from an earlier run, or another cut's).
    #[must_use]
    pub fn resume(lights: usize, split: Split, tree: CutTree) -> Self {
        CoherentCut {
            tree: Some(tree),
            ..CoherentCut::new(lights, split)
        }
    }

    /// The last frame's tree, which the next frame's cut follows.
    #[must_use]
    pub fn tree(&self) -> Option<&CutTree> {
        self.tree.as_ref()
    }

    /// Forgets the history: the next frame is cut as a first frame (a shot cut).
    pub fn restart(&mut self) {
        self.tree = None;
    }
}

/// The coherent cut of a probe whose energy table `ws` holds, following the previous
/// frame's tree; returns this frame's tree. The median rule first cuts the frame's compact
/// sources out ([`sources`]) and cuts the rest; the variance rule keeps the greedy tree.
fn cut_tabled(
    ws: &mut Workspace,
    probe: &Probe,
    lights: usize,
    split: Split,
    previous: Option<&CutTree>,
) -> (FrameCut, CutTree) {
    let energetic_pixels = ws.table.as_ref().map_or(0, |t| t.count(t.full()));
    let frame_cut = |lights| FrameCut {
        lights,
        energetic_pixels,
        error_estimate: None,
    };
    let sources = match ws.table.as_ref().filter(|_| energetic_pixels > 0) {
        None => return (frame_cut(Vec::new()), CutTree::default()),
        // The kept greedy variance tree isolates a compact sun by itself (a point has no
        // spread); cutting sources out of it measured worse on every study sequence.
        Some(_) if split == Split::Variance => Sources::default(),
        Some(table) => sources(probe, table, lights, previous.map(|p| p.sources)),
    };
    if sources.slots == 0 {
        ws.prepare(probe, split);
        let (out, tree) = match ws.table.as_ref() {
            Some(t) => coherent_lights(probe, t, ws.moments_for(split), lights, previous),
            None => (Vec::new(), CutTree::default()),
        };
        return (frame_cut(out), tree);
    }
    // The sources, each a light of (its weight of) its own pixel; the rest of the
    // frame, without them, cut coherently for the lights left.
    let w = probe.width;
    let mut rest = probe.clone();
    for &(i, weight) in &sources.pixels {
        let keep = (1.0 - weight) as f32;
        rest.rgb[i] = rest.rgb[i].map(|c| c * keep);
    }
    let mut rest_table = ws.rest.take().unwrap_or_default();
    rest_table.rebuild(&rest);
    ws.prepare(&rest, split);
    let (mut out, mut tree) = coherent_lights(
        &rest,
        &rest_table,
        ws.moments_for(split),
        lights - sources.slots,
        previous,
    );
    ws.rest = Some(rest_table);
    tree.sources = sources.slots;
    // What the rest lost of each source pixel, radiance × solid angle: rest and
    // sources sum to the frame. (A weight too small to change the f32 pixel leaves
    // nothing, and no light.)
    let d_omega = crate::sphere::row_solid_angles(w, probe.height);
    let (pixels, parts): (Vec<FracRegion>, Vec<[f64; 3]>) = sources
        .pixels
        .iter()
        .filter_map(|&(i, _)| {
            let (a, b) = (probe.rgb[i], rest.rgb[i]);
            let part = [0, 1, 2].map(|c| (a[c] as f64 - b[c] as f64) * d_omega[i / w]);
            let (x, y) = ((i % w) as f64, (i / w) as f64);
            let pixel = FracRegion {
                x0: x,
                y0: y,
                x1: x + 1.0,
                y1: y + 1.0,
            };
            part.iter().any(|&c| c > 0.0).then_some((pixel, part))
        })
        .unzip();
    // Each pixel holds energy (it is above the source threshold), so place_frac keeps
    // every one, in order: its direction and region, with the part as its rgb.
    let placed = place_frac(probe, &pixels);
    out.extend(
        placed
            .into_iter()
            .zip(parts)
            .map(|(l, rgb)| Light { rgb, ..l }),
    );
    (frame_cut(out), tree)
}

/// The coherent cut's lights of `probe`, from its energy table `table` and, for
/// [`Split::Variance`], its moment tables `moments`.
fn coherent_lights(
    probe: &Probe,
    table: &EnergyTable,
    moments: Option<&variance::MomentTable>,
    lights: usize,
    previous: Option<&CutTree>,
) -> (Vec<Light>, CutTree) {
    if moments.is_some() {
        let (regions, greedy) = super::greedy::greedy_regions(
            table,
            moments,
            lights,
            previous.and_then(|p| p.greedy.as_ref()),
        );
        let tree = CutTree {
            lights,
            seam: greedy.seam,
            width: greedy.width,
            greedy: Some(greedy),
            ..Default::default()
        };
        return (place_frac(probe, &regions), tree);
    }
    let (regions, tree) = coherent_regions(table, moments, lights, previous);
    (place_frac(probe, &regions), tree)
}
