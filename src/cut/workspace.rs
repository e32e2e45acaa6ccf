//! The cut of one frame: a workspace that keeps its tables from frame to frame.

use super::settings::{CutSettings, FrameCut, Split};
use super::{adaptive, median, place, sat, sink, variance};
use crate::probe::Probe;

/// Cuts a sanitised probe (see [`Probe::sanitize`]) into lights.
#[must_use]
pub fn cut_probe(probe: &Probe, settings: &CutSettings) -> FrameCut {
    Workspace::default().cut(probe, settings)
}

/// The tables a frame's cut reads, built apart from the cut: a sequence's coming frames
/// are tabled in parallel while the coherent cut, which must take frames in order, cuts
/// the frame before ([`super::coherent::CoherentCut::cut_prepared`]).
#[derive(Debug, Clone, Default)]
pub struct FrameTables {
    energy: sat::EnergyTable,
    moments: Option<variance::MomentTable>,
}

impl FrameTables {
    /// The tables of a sanitised probe for a cut with `split`.
    #[must_use]
    pub fn new(probe: &Probe, split: Split) -> Self {
        FrameTables {
            energy: sat::EnergyTable::new(probe),
            moments: (split == Split::Variance).then(|| variance::MomentTable::new(probe)),
        }
    }

    /// A sink that sanitises a frame's rows as a reader decodes them and fills these tables
    /// for a cut with `split`.
    pub fn sink(&mut self, split: Split) -> sink::SanitizingSink<'_> {
        if split == Split::Variance {
            self.moments.get_or_insert_with(Default::default);
        } else {
            self.moments = None;
        }
        sink::SanitizingSink::with_moments(&mut self.energy, self.moments.as_mut())
    }
}

/// The memory a cut needs (the summed-area tables), kept between frames so that a
/// sequence allocates it once per thread rather than once per frame.
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    pub(crate) table: Option<sat::EnergyTable>,
    /// Moment tables, built only for [`Split::Variance`].
    moments: Option<variance::MomentTable>,
    /// The moment tables are those of the frame whose energy table this workspace holds
    /// (built by [`prepare`](Self::prepare), filled by a [`sink`](Self::sink), or
    /// installed with [`FrameTables`]), so `prepare` has nothing to build.
    moments_current: bool,
}

impl Workspace {
    /// Cuts a sanitised probe into lights, reusing this workspace's tables.
    pub fn cut(&mut self, probe: &Probe, settings: &CutSettings) -> FrameCut {
        self.table_mut().rebuild(probe);
        self.cut_tabled(probe, settings)
    }

    /// A sink that sanitises a frame's rows as a reader decodes them and fills this
    /// workspace's tables for a cut with `split`; then [`cut_tabled`](Self::cut_tabled) or
    /// [`cut_budgeted`](Self::cut_budgeted).
    pub(crate) fn sink(&mut self, split: Split) -> sink::SanitizingSink<'_> {
        let variance = split == Split::Variance;
        self.moments_current = variance;
        let table = self.table.get_or_insert_with(Default::default);
        let moments = variance.then(|| self.moments.get_or_insert_with(Default::default));
        sink::SanitizingSink::with_moments(table, moments)
    }

    /// The energy table alone, to rebuild from a probe or to fill through a
    /// [`sink::SanitizingSink`] (see [`sink`](Self::sink) for both tables); then
    /// [`cut_tabled`](Self::cut_tabled), which builds the moment tables if its split needs
    /// them.
    pub(crate) fn table_mut(&mut self) -> &mut sat::EnergyTable {
        self.moments_current = false;
        self.table.get_or_insert_with(Default::default)
    }

    /// Takes a frame's tables, built elsewhere, for the next cut of that frame.
    pub(crate) fn install(&mut self, tables: FrameTables) {
        self.table = Some(tables.energy);
        self.moments_current = tables.moments.is_some();
        if tables.moments.is_some() {
            self.moments = tables.moments;
        }
    }

    /// The moment tables a coherent cut with `split` balances spread by, if any.
    pub(crate) fn moments_for(&self, split: Split) -> Option<&variance::MomentTable> {
        match split {
            Split::Variance => self.moments.as_ref(),
            Split::Median => None,
        }
    }

    /// The cut of a probe whose energy table this workspace holds (the moment tables a
    /// variance cut needs are built here from the probe).
    pub(crate) fn cut_tabled(&mut self, probe: &Probe, settings: &CutSettings) -> FrameCut {
        self.prepare(probe, settings.split);
        self.cut_prepared(probe, settings)
    }

    /// Builds the tables beyond the energy table that `split` needs, once per frame.
    pub(crate) fn prepare(&mut self, probe: &Probe, split: Split) {
        if split == Split::Variance && !self.moments_current {
            self.moments
                .get_or_insert_with(Default::default)
                .rebuild(probe);
            self.moments_current = true;
        }
    }

    /// The cut, once [`prepare`](Self::prepare) has built the tables for its split.
    fn cut_prepared(&self, probe: &Probe, settings: &CutSettings) -> FrameCut {
        let (Some(table), moments) = (&self.table, &self.moments) else {
            return FrameCut {
                lights: Vec::new(),
                energetic_pixels: 0,
                error_estimate: None,
            };
        };
        let table = table.over(probe);
        let regions = match (settings.split, moments) {
            (Split::Variance, Some(moments)) => variance::variance_cut(
                &variance::VarianceTables {
                    energy: table,
                    moments: moments.over(table),
                },
                settings.lights,
            ),
            _ => median::median_cut(&table, settings.lights),
        };
        FrameCut {
            lights: place::place_lights(
                probe,
                &regions,
                settings.placement,
                Some(table.placement()),
            ),
            energetic_pixels: table.count_all(),
            error_estimate: None,
        }
    }

    /// The cut of a probe whose energy table this workspace holds, under a budget: the
    /// count found for a target error (see [`adaptive`]) or the fixed count, then small
    /// lights merged away.
    pub(crate) fn cut_budgeted(
        &mut self,
        probe: &Probe,
        settings: &CutSettings,
        budget: &adaptive::Budget,
    ) -> FrameCut {
        let reference = budget
            .max_error
            .map(|_| adaptive::ErrorReference::new(probe));
        let mut cut = match (&reference, budget.max_error) {
            (Some(reference), Some(target)) => {
                self.prepare(probe, settings.split);
                let mut energetic_pixels = 0;
                let (lights, error) = adaptive::smallest_count(
                    target,
                    budget.max_lights,
                    |n| {
                        let cut = self.cut_tabled(
                            probe,
                            &CutSettings {
                                lights: n,
                                ..*settings
                            },
                        );
                        energetic_pixels = cut.energetic_pixels;
                        cut.lights
                    },
                    |lights| reference.error(lights),
                );
                FrameCut {
                    lights,
                    energetic_pixels,
                    error_estimate: Some(error),
                }
            }
            _ => self.cut_tabled(probe, settings),
        };
        if let Some(share) = budget.min_share {
            cut.lights =
                adaptive::merge_small(std::mem::take(&mut cut.lights), share, probe.luminance);
            if let Some(reference) = &reference {
                cut.error_estimate = Some(reference.error(&cut.lights));
            }
        }
        cut
    }
}
