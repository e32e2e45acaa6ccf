//! The one pass over a decoded frame: each row sanitised and added to the energy table
//! (and, for the variance split, to the moment tables) while it is in cache.

use super::moments::MomentTable;
use super::sat::EnergyTable;
use crate::probe::{
    feed_rows, sanitize_pixels, NonFinite, NonFinitePixels, PixelCounts, Probe, RowSink,
};

impl EnergyTable {
    /// Sanitises a probe (see [`Probe::sanitize`]) and builds its tables in one pass, each
    /// row cleaned while it is in cache. Err as `sanitize` does.
    ///
    /// # Errors
    ///
    /// [`NonFinitePixels`] (their count) under [`NonFinite::Error`].
    pub fn rebuild_sanitizing(
        &mut self,
        probe: &mut Probe,
        policy: NonFinite,
    ) -> Result<PixelCounts, NonFinitePixels> {
        let mut sink = SanitizingSink::new(self);
        sink.begin(probe.width, probe.height, probe.luminance);
        feed_rows(probe, 0, &mut sink);
        sink.finish(policy)
    }
}

/// Sanitises rows as they arrive and feeds them to an [`EnergyTable`] (and, for the
/// variance split, to its moment tables): the one place where a decoded frame is cleaned
/// and tabled in a single touch of each row.
pub struct SanitizingSink<'t> {
    table: &'t mut EnergyTable,
    moments: Option<&'t mut MomentTable>,
    counts: PixelCounts,
}

impl RowSink for SanitizingSink<'_> {
    fn begin(&mut self, width: usize, height: usize, luminance: [f64; 3]) {
        self.counts = PixelCounts::default();
        self.table.begin(width, height, luminance);
        if let Some(m) = self.moments.as_mut() {
            m.begin(width, height);
        }
    }

    /// Cleans the next row in place and adds it to the tables.
    ///
    /// Compiled for AVX2 where the CPU has it (`crate::simd::wide`, the same bits).
    fn row(&mut self, row: &mut [[f32; 3]]) {
        crate::simd::wide(
            #[inline(always)]
            || self.row_body(row),
        );
    }
}

impl SanitizingSink<'_> {
    #[inline(always)]
    pub(crate) fn row_body(&mut self, row: &mut [[f32; 3]]) {
        let c = sanitize_pixels(row);
        self.counts.negative += c.negative;
        self.counts.nonfinite += c.nonfinite;
        let before = self.table.rows_in;
        self.table.push_row_body(row);
        if let Some(m) = self.moments.as_mut() {
            if self.table.rows_in > before {
                m.push_energies(&self.table.scratch);
            }
        }
    }
}

impl<'t> SanitizingSink<'t> {
    pub fn new(table: &'t mut EnergyTable) -> Self {
        SanitizingSink::with_moments(table, None)
    }

    /// A sink that also fills `moments` from each row's energies.
    pub fn with_moments(table: &'t mut EnergyTable, moments: Option<&'t mut MomentTable>) -> Self {
        SanitizingSink {
            table,
            moments,
            counts: PixelCounts::default(),
        }
    }

    /// The sanitised pixels' counts once every row is in; Err for non-finite pixels under
    /// [`NonFinite::Error`].
    ///
    /// # Errors
    ///
    /// [`NonFinitePixels`] (their count) under [`NonFinite::Error`].
    pub fn finish(self, policy: NonFinite) -> Result<PixelCounts, NonFinitePixels> {
        if self.counts.nonfinite > 0 && policy == NonFinite::Error {
            return Err(NonFinitePixels(self.counts.nonfinite));
        }
        Ok(self.counts)
    }
}
