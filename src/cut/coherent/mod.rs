//! The temporally coherent cut, for sequences: each frame is cut with the previous
//! frame's tree, the kept greedy tree of `super::greedy` (both split rules), so that
//! lights move and change continuously with the lighting instead of jumping a pixel or a
//! subtree at a time. Each split keeps its axis and, within a dead band, its position;
//! the seam turns with the lighting; splits fall at sub-pixel positions.
//!
//! Sub-pixel positions are exact: the summed-area table of a piecewise-constant image is
//! bilinear between its entries, so the energy of a region with fractional bounds, and the
//! position that gives a part a target energy, follow from it without approximation.
//! A region's light integrates its pixels weighted by how much of each the region covers;
//! coverages of neighbouring regions sum to one, so the lights still sum to ∫ L dΩ.
//!
//! With the median rule, a frame's compact sources are cut out first ([`sources`]): the
//! pixels that hold about a light's share E/N of the energy or more seed them, each source
//! takes those pixels and the ones within two pixels of them, and it is given lights of
//! its own: one for a small sun, more for a wide one ([`source_lights`]), moving with it.
//! The rest of the frame, cut without it for the other lights, holds still. A pixel's part
//! in a source ramps with its energy, and a sun whose pixels cross the threshold one by
//! one stays one source, so the rest's light count and tree do not change with them.
//! (The variance rule needs no sources: a point has no spread, so its tree isolates a
//! compact sun by itself.)
//!
//! Unlike the per-frame cut, a region may hold a fraction of a pixel, so a pixel just
//! below the source threshold can be shared by two lights at (almost) one direction, and
//! a region of a dark frame part may hold no energy: such lights are dropped.

mod blob;
mod frac;
mod place;
mod seam;
mod sources;
mod taken;
pub(crate) mod tree;

pub use blob::source_lights;
pub use frac::{frac_energy, FracRegion};
pub use place::place_frac;
pub use sources::{sources, Source, Sources};

use place::place_frac_without;

use super::sat::EnergyTable;
use super::settings::{FrameCut, Split};
use super::variance;
use super::workspace::{FrameTables, Workspace};
use crate::light::Light;
use crate::probe::Probe;
use crate::sphere;
use glam::DVec3;
use std::f64::consts::PI;

/// What the next frame's cut starts from: the kept greedy tree (`super::greedy`), with
/// its seam, and the compact sources the frame gave lights of their own.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CutTree {
    /// Where the cut's root begins, in columns from the frame's left edge, in [0, W).
    pub seam: f64,
    pub width: usize,
    /// The compact sources cut out (see [`sources`]): each one's energy centroid and how
    /// many lights it was cut into. The tree holds the other lights.
    pub sources: Vec<(DVec3, usize)>,
    /// The kept greedy tree.
    pub greedy: Option<tree::GreedyTree>,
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
    /// With an error bound: the bound, and the count the last frame was cut with.
    budget: Option<(CountBudget, usize)>,
    /// The least share of a frame's energy a light may hold (0: none).
    min_share: f64,
    /// The last frame's lights before the minimum share's merges: each one's direction,
    /// and for those merged away the direction of the light (before the merges) that took
    /// it.
    last_merge: Vec<(DVec3, Option<DVec3>)>,
}

/// A light merged away under a minimum share comes back only when it holds this × the
/// share, so that a light near the share does not come and go from frame to frame.
pub(crate) const SHARE_MARGIN: f64 = 1.25;

/// Each light's least share under a minimum share `share`, and the receiver it had: for a
/// light whose nearest light of the last frame was merged away (see
/// [`CoherentCut::with_min_share`]), `SHARE_MARGIN` × the share and the direction of
/// that light's receiver; the share itself and none otherwise.
fn shares_after(
    lights: &[Light],
    share: f64,
    last: &[(DVec3, Option<DVec3>)],
) -> (Vec<f64>, Vec<Option<DVec3>>) {
    lights
        .iter()
        .map(|l| {
            let nearest = last
                .iter()
                .max_by(|a, b| l.direction.dot(a.0).total_cmp(&l.direction.dot(b.0)));
            match nearest {
                Some(&(_, Some(receiver))) => (SHARE_MARGIN * share, Some(receiver)),
                _ => (share, None),
            }
        })
        .unzip()
}

/// An error bound the coherent variance cut meets frame by frame with as few lights as it
/// can ([`CoherentCut::adaptive`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CountBudget {
    /// Diffuse RMS error (a fraction) every frame must meet, as `--max-error` measures it
    /// ([`crate::cut::adaptive::ErrorReference`]).
    pub max_error: f64,
    /// The most lights a frame may have.
    pub max_lights: usize,
}

/// A light dies (two leaves merge) only when the frame still meets this fraction of the
/// bound without it, so that the count does not chatter around the bound.
pub(crate) const DEATH_MARGIN: f64 = 0.8;

/// One count tried under an error bound ([`CoherentCut::adaptive`]).
struct Attempt {
    /// The lights after the minimum share's merges.
    lights: Vec<Light>,
    /// The tree they were cut with.
    tree: CutTree,
    /// Their estimated diffuse error.
    error: f64,
    /// How many lights the tree cut (before the merges; fewer than asked when the frame
    /// has fewer pixels with energy).
    cut: usize,
    /// What the merges took where, for the next frame.
    merges: Vec<(DVec3, Option<DVec3>)>,
}

impl CoherentCut {
    /// A cut of `lights` lights with the split rule `split`, with no history yet.
    ///
    /// # Errors
    ///
    /// A count outside 1 to [`crate::cut::MAX_LIGHTS`].
    pub fn new(lights: usize, split: Split) -> crate::Result<Self> {
        Ok(Self::of(
            crate::cut::settings::check_count("light count", lights)?,
            split,
        ))
    }

    /// [`new`](Self::new) of a count already checked (or, under a budget, capped).
    fn of(lights: usize, split: Split) -> Self {
        CoherentCut {
            lights,
            split,
            workspace: Workspace::default(),
            tree: None,
            budget: None,
            min_share: 0.0,
            last_merge: Vec::new(),
        }
    }

    /// The same cut with no light under `share` of its frame's energy: each frame's lights
    /// under it are merged into their nearest neighbour as the per-frame
    /// [`super::adaptive::merge_small`] does, while the kept tree goes on with every
    /// region, so that a light that rises above the share again comes back where it was.
    /// With hysteresis: a light whose nearest light of the last frame was merged away needs
    /// `SHARE_MARGIN` × the share to stay, and goes to that light's receiver while it is
    /// near enough (`super::adaptive::RECEIVER_MARGIN`). Under an error bound the bound is
    /// met after the merges.
    ///
    /// # Errors
    ///
    /// A share outside [0, 1].
    pub fn with_min_share(self, share: f64) -> crate::Result<Self> {
        if !(0.0..=1.0).contains(&share) {
            return Err(crate::Error::Settings(format!(
                "a minimum share of {share}: a share of the frame's energy is at most 100% (1.0)"
            )));
        }
        Ok(CoherentCut {
            min_share: share,
            ..self
        })
    }

    /// The coherent variance cut with a count that follows the lighting: each frame has the
    /// fewest lights (at most `budget.max_lights`) whose diffuse error meets
    /// `budget.max_error`, found from the last frame's count. A light is born when the
    /// frame needs it, by splitting the leaf with the largest spread of the kept tree
    /// (every other region stays as it is), one at a time until the bound is met; one dies,
    /// by merging the two leaves of the smallest spread, only when the frame meets
    /// `DEATH_MARGIN` × the bound without it, at most one per frame. The first frame
    /// searches its count as the per-frame adaptive cut does.
    #[must_use]
    pub fn adaptive(budget: CountBudget) -> Self {
        CoherentCut {
            budget: Some((budget, 0)),
            ..CoherentCut::of(budget.max_lights.max(1), Split::Variance)
        }
    }

    /// Cuts the next frame (a sanitised probe) following the previous frame's tree, and
    /// keeps this frame's tree for the next. A frame without energy gives no lights and
    /// leaves the history as it was.
    pub fn cut(&mut self, probe: &Probe) -> FrameCut {
        self.workspace.table_mut().rebuild(probe);
        self.cut_installed(probe)
    }

    /// [`cut`](Self::cut) of a frame whose tables were built ahead, for the split this cut
    /// was made with (so that they can be built in parallel for the frames to come). The
    /// result is the same as `cut`'s.
    pub fn cut_prepared(&mut self, probe: &Probe, tables: FrameTables) -> FrameCut {
        self.workspace.install(tables);
        self.cut_installed(probe)
    }

    /// The split this cut balances its regions by.
    #[must_use]
    pub fn split(&self) -> Split {
        self.split
    }

    /// The cut of a frame whose energy table the workspace holds.
    fn cut_installed(&mut self, probe: &Probe) -> FrameCut {
        if let Some((budget, count)) = self.budget {
            return self.cut_adaptive(probe, budget, count);
        }
        let (cut, tree) = match self.tree.as_ref() {
            Some(previous) => cut_tabled(
                &mut self.workspace,
                probe,
                self.lights,
                self.split,
                Some(previous),
            ),
            None => first_cut(&mut self.workspace, probe, self.lights, self.split),
        };
        if cut.lights.is_empty() {
            return cut;
        }
        self.tree = Some(tree);
        let (lights, last) = merged(cut.lights, self.min_share, &self.last_merge, probe);
        self.last_merge = last;
        FrameCut { lights, ..cut }
    }

    /// [`cut`](Self::cut) under a count budget, from the last frame's count.
    fn cut_adaptive(&mut self, probe: &Probe, budget: CountBudget, count: usize) -> FrameCut {
        let min_share = self.min_share;
        let ws = &mut self.workspace;
        ws.prepare(probe, Split::Variance);
        let moments = ws.moments_for(Split::Variance);
        let energetic_pixels = ws.table.as_ref().map_or(0, |t| t.over(probe).count_all());
        let Some(table) = ws.table.as_ref().filter(|_| energetic_pixels > 0) else {
            return FrameCut {
                lights: Vec::new(),
                energetic_pixels,
                error_estimate: None,
            };
        };
        let reference = super::adaptive::ErrorReference::new(probe);
        let previous = self.tree.as_ref();
        let target = budget.max_error;
        let max = budget.max_lights.max(1);
        let last_merge = &self.last_merge;
        let attempt = |n: usize, from: Option<&CutTree>| {
            let (lights, tree) = coherent_lights(probe, table, moments, n, from, 0.0, &[]);
            let cut = lights.len();
            let (lights, merges) = merged(lights, min_share, last_merge, probe);
            Attempt {
                error: reference.error(&lights),
                lights,
                tree,
                cut,
                merges,
            }
        };
        let best = match previous.filter(|_| count > 0) {
            None => {
                // The first frame: the smallest count, as the per-frame adaptive cut finds it.
                let (lights, _) = super::adaptive::smallest_count(
                    target,
                    max,
                    |n| coherent_lights(probe, table, moments, n, None, 0.0, &[]).0,
                    |l| reference.error(&merged(l.to_vec(), min_share, last_merge, probe).0),
                );
                attempt(lights.len().max(1), None)
            }
            Some(prev) => {
                let mut n = count.min(max);
                let mut best = attempt(n, Some(prev));
                if best.error > target {
                    // Births, one at a time, until the bound is met.
                    while best.error > target && n < max && best.cut == n {
                        n += 1;
                        best = attempt(n, Some(prev));
                    }
                } else if n > 1 {
                    let fewer = attempt(n - 1, Some(prev));
                    if fewer.error <= DEATH_MARGIN * target {
                        best = fewer;
                    }
                }
                best
            }
        };
        let Attempt {
            lights,
            tree,
            error,
            cut,
            merges,
        } = best;
        if !lights.is_empty() {
            self.budget = Some((budget, cut));
            self.tree = Some(tree);
            self.last_merge = merges;
        }
        FrameCut {
            lights,
            energetic_pixels,
            error_estimate: Some(error),
        }
    }

    /// A cut that goes on from a frame's tree (kept from an earlier run, or another cut's).
    ///
    /// # Errors
    ///
    /// A count outside 1 to [`crate::cut::MAX_LIGHTS`].
    pub fn resume(lights: usize, split: Split, tree: CutTree) -> crate::Result<Self> {
        Ok(CoherentCut {
            tree: Some(tree),
            ..CoherentCut::new(lights, split)?
        })
    }

    /// The last frame's tree, which the next frame's cut follows.
    #[must_use]
    pub fn tree(&self) -> Option<&CutTree> {
        self.tree.as_ref()
    }

    /// Forgets the history: the next frame is cut as a first frame (a shot cut).
    pub fn restart(&mut self) {
        self.tree = None;
        self.last_merge.clear();
    }
}

/// The coherent cut of a probe whose energy table `ws` holds, following the previous
/// frame's tree; returns this frame's tree. The median rule first cuts the frame's compact
/// sources out ([`sources`]) and cuts the rest; the variance rule takes no sources.
fn cut_tabled(
    ws: &mut Workspace,
    probe: &Probe,
    lights: usize,
    split: Split,
    previous: Option<&CutTree>,
) -> (FrameCut, CutTree) {
    let found = frame_sources(ws, probe, lights, split, previous);
    cut_with(ws, probe, lights, split, previous, 0.0, &found)
}

/// What a frame's cut starts from: its pixels with energy, and the compact sources the
/// median rule cuts out (none for the variance rule, or for a frame without energy); the
/// workspace's tables for `split` are built.
fn frame_sources(
    ws: &mut Workspace,
    probe: &Probe,
    lights: usize,
    split: Split,
    previous: Option<&CutTree>,
) -> (u64, Sources) {
    let energetic_pixels = ws.table.as_ref().map_or(0, |t| t.over(probe).count_all());
    let sources = match ws.table.as_ref().filter(|_| energetic_pixels > 0) {
        // The kept greedy variance tree isolates a compact sun by itself (a point has no
        // spread); cutting sources out of it measured worse on every study sequence.
        Some(table) if split == Split::Median => sources(
            probe,
            &table.over(probe),
            lights,
            previous.map_or(&[][..], |p| &p.sources[..]),
        ),
        _ => Sources::default(),
    };
    ws.prepare(probe, split);
    (energetic_pixels, sources)
}

/// [`cut_tabled`] once [`frame_sources`] has found (energetic pixels, sources), for a
/// first frame's seam `first_turn` of a turn past its content's.
fn cut_with(
    ws: &Workspace,
    probe: &Probe,
    lights: usize,
    split: Split,
    previous: Option<&CutTree>,
    first_turn: f64,
    (energetic_pixels, sources): &(u64, Sources),
) -> (FrameCut, CutTree) {
    let frame_cut = |lights| FrameCut {
        lights,
        energetic_pixels: *energetic_pixels,
        error_estimate: None,
    };
    let Some(table) = ws.table.as_ref().filter(|_| *energetic_pixels > 0) else {
        return (frame_cut(Vec::new()), CutTree::default());
    };
    let moments = ws.moments_for(split);
    let (mut out, mut tree) =
        cut_around(probe, table, moments, lights, previous, first_turn, sources);
    // Sources that hold most of a tiny frame can leave the rest fewer pixels than lights:
    // such a frame is cut without them, so that it still has min(N, pixels with energy).
    let want = (*energetic_pixels as usize).min(lights);
    if out.len() < want && sources.slots() > 0 {
        (out, tree) = cut_around(
            probe,
            table,
            moments,
            lights,
            previous,
            first_turn,
            &Sources::default(),
        );
    }
    (frame_cut(out), tree)
}

/// Seams a first frame is cut from, a 1/`SEAM_CANDIDATES` turn apart from its content's
/// ([`seam::content_seam`]): where a cut's root begins decides its whole tree, and over
/// these the error of one probe's 64 lights ranged ±10-15% about the per-frame cut's,
/// whose seam is the frame's edge (docs/stability.md). The first frame keeps the one whose
/// lights have the least diffuse error; the tree then follows the lighting from there.
pub(crate) const SEAM_CANDIDATES: usize = 16;

/// Normals a first frame's seams are judged on.
const SEAM_NORMALS: usize = 1024;

/// A first frame's cut: from the seam, of the [`SEAM_CANDIDATES`], whose lights have the
/// least diffuse error against the frame's exact irradiance (every pixel integrated) on
/// `SEAM_NORMALS` Fibonacci normals turned with the content's seam, so that a turned frame
/// chooses the turned seam, and a frame × a gain the same one ([`best_seam`]). A frame
/// wider than [`super::adaptive::COARSE_WIDTH`] ranks its seams by the cuts of a copy
/// averaged over blocks to that width (its solid angles kept), against that copy's exact
/// irradiance (diffuse irradiance is smooth), and is cut once, from the seam chosen.
fn first_cut(
    ws: &mut Workspace,
    probe: &Probe,
    lights: usize,
    split: Split,
) -> (FrameCut, CutTree) {
    let found = frame_sources(ws, probe, lights, split, None);
    let factor = super::adaptive::coarse_factor(probe.width);
    if factor > 1 {
        let coarse = block_mean(probe, factor);
        let mut small = Workspace::default();
        small.table_mut().rebuild(&coarse);
        let small_found = frame_sources(&mut small, &coarse, lights, split, None);
        let k = best_seam(&coarse, &small, lights, split, &small_found).0;
        return cut_with(ws, probe, lights, split, None, turn_of(k), &found);
    }
    best_seam(probe, ws, lights, split, &found).1
}

/// Seam k's fraction of a turn past the content's.
fn turn_of(k: usize) -> f64 {
    k as f64 / SEAM_CANDIDATES as f64
}

/// Of the cuts of `frame` (its tables in `ws`, its sources `found`) from its
/// [`SEAM_CANDIDATES`] seams, the index and cut of the one whose lights have the least
/// diffuse error (the first within [`tree::TIE`]), judged against the frame's exact
/// irradiance on `SEAM_NORMALS` normals turned with the first cut's seam (the content's).
/// The seams are cut in parallel, each on its own copy of the tables, and chosen in their
/// order: the same for any thread count.
fn best_seam(
    frame: &Probe,
    ws: &Workspace,
    lights: usize,
    split: Split,
    found: &(u64, Sources),
) -> (usize, (FrameCut, CutTree)) {
    use rayon::iter::{IntoParallelIterator, ParallelIterator};
    let first = cut_with(ws, frame, lights, split, None, 0.0, found);
    if first.0.lights.is_empty() || frame.width == 0 {
        return (0, first);
    }
    // Longitude falls as the column grows: a frame turned by s columns has its content at
    // λ − 2πs/W, and the normals turn with it.
    let turn = glam::DMat3::from_rotation_y(-2.0 * PI * first.1.seam / frame.width as f64);
    let normals = sphere::fibonacci_sphere(SEAM_NORMALS)
        .into_iter()
        .map(|n| turn * n)
        .collect();
    let reference = super::adaptive::ErrorReference::on(frame, normals);
    let error = |l: &[Light]| reference.error(l);
    // A table's block cache is a cell: each seam gets its own copy (small: the frame is at
    // most `COARSE_WIDTH` across here).
    let copies: Vec<(usize, Workspace)> = (1..SEAM_CANDIDATES).map(|k| (k, ws.clone())).collect();
    let others: Vec<(f64, (FrameCut, CutTree))> = copies
        .into_par_iter()
        .map(|(k, own)| {
            let c = cut_with(&own, frame, lights, split, None, turn_of(k), found);
            (error(&c.0.lights), c)
        })
        .collect();
    let mut best = (error(&first.0.lights), 0, first);
    for (k, (e, c)) in (1..).zip(others) {
        if e < best.0 * (1.0 - tree::TIE) {
            best = (e, k, c);
        }
    }
    (best.1, best.2)
}

/// The frame averaged over `f`×`f` blocks (the last ones in a row or column may be
/// narrower): each block's radiance is its pixels' mean weighted by their solid angles, so
/// it holds (to the solid angles' midpoint rule) the energy they held.
fn block_mean(probe: &Probe, f: usize) -> Probe {
    let (w, h) = (probe.width.div_ceil(f), probe.height.div_ceil(f));
    let fine = sphere::row_solid_angles(probe.width, probe.height);
    let mut rgb = vec![[0.0f32; 3]; w * h];
    for (by, row) in rgb.chunks_mut(w).enumerate() {
        for (bx, out) in row.iter_mut().enumerate() {
            let (mut sum, mut omega) = ([0.0f64; 3], 0.0f64);
            for y in by * f..((by + 1) * f).min(probe.height) {
                for x in bx * f..((bx + 1) * f).min(probe.width) {
                    let p = probe.rgb[y * probe.width + x];
                    for ch in 0..3 {
                        sum[ch] += p[ch] as f64 * fine[y];
                    }
                    omega += fine[y];
                }
            }
            *out = sum.map(|s| (s / omega) as f32);
        }
    }
    Probe {
        width: w,
        height: h,
        rgb,
        luminance: probe.luminance,
    }
}

/// The lights of a frame with `sources` cut out: each source's own lights
/// ([`source_lights`]), and the rest of the frame, without what the sources took, cut
/// coherently for the other lights. The cut and its lights see the frame's own tables and
/// pixels less what the sources took.
fn cut_around(
    probe: &Probe,
    table: &EnergyTable,
    moments: Option<&variance::MomentTable>,
    lights: usize,
    previous: Option<&CutTree>,
    first_turn: f64,
    sources: &Sources,
) -> (Vec<Light>, CutTree) {
    let (w, h) = (probe.width, probe.height);
    let d_omega = crate::sphere::row_solid_angles(w, h);
    let mut taken: Vec<taken::Taken> = sources
        .pixels
        .iter()
        .map(|&(i, weight)| taken::Taken {
            x: i % w,
            y: i / w,
            weight,
            energy: weight * probe.y(probe.rgb[i]) * d_omega[i / w],
        })
        .collect();
    // By row, so that a region looks only at the parts in its rows.
    taken.sort_by_key(|p| (p.y, p.x));
    let (mut out, mut tree) = coherent_lights(
        probe,
        table,
        moments,
        lights - sources.slots(),
        previous,
        first_turn,
        &taken,
    );
    tree.sources = sources.list.iter().map(|s| (s.centre, s.lights)).collect();
    // Each source's lights: what it took of its pixels (rest and sources sum to the frame).
    out.extend(sources.lights(probe, &d_omega));
    (out, tree)
}

/// `lights` with those under the minimum share `share` merged away, each light's share
/// and receiver from [`shares_after`] the last frame's merges `last`; and what this frame
/// merged into what, for the next.
fn merged(
    lights: Vec<Light>,
    share: f64,
    last: &[(DVec3, Option<DVec3>)],
    probe: &Probe,
) -> (Vec<Light>, Vec<(DVec3, Option<DVec3>)>) {
    if share <= 0.0 {
        return (lights, Vec::new());
    }
    let directions: Vec<DVec3> = lights.iter().map(|l| l.direction).collect();
    let (shares, keep) = shares_after(&lights, share, last);
    let (lights, receivers) =
        super::adaptive::merge_below_into(lights, &shares, &keep, probe.luminance);
    let record = receivers
        .iter()
        .zip(&directions)
        .map(|(r, &d)| (d, r.map(|j| directions[j])))
        .collect();
    (lights, record)
}

/// The coherent cut's lights of `probe`, from its energy table `table` and, for
/// [`Split::Variance`], its moment tables `moments`, without the parts of pixels `taken`
/// (the sources').
fn coherent_lights(
    probe: &Probe,
    table: &EnergyTable,
    moments: Option<&variance::MomentTable>,
    lights: usize,
    previous: Option<&CutTree>,
    first_turn: f64,
    taken: &[taken::Taken],
) -> (Vec<Light>, CutTree) {
    let table = table.over(probe);
    let moments = moments.map(|m| m.over(table));
    let rule = match moments.as_ref() {
        Some(m) => tree::Rule::Variance(m),
        None => tree::Rule::Median,
    };
    let table = &table;
    let (regions, greedy) = tree::greedy_regions(
        table,
        rule,
        lights,
        previous.and_then(|p| p.greedy.as_ref()),
        first_turn,
        taken,
    );
    let tree = CutTree {
        seam: greedy.seam,
        width: greedy.width,
        greedy: Some(greedy),
        ..Default::default()
    };
    let lights = place_frac_without(probe, &regions, Some(table.placement()), taken);
    (lights, tree)
}
