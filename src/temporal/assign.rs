//! Optimal assignment between two sets with forbidden pairs, over the allowed pairs only.
//!
//! Costs are quantised to integers before the solver sees them, so it works in exact
//! arithmetic (deterministic, and no NaN or infinity can reach it: those are forbidden
//! pairs). A forbidden pair costs more than every allowed pair of any assignment together,
//! so the result first has as many allowed pairs as possible, then the least total cost.
//!
//! The solver is shortest augmenting paths (Jonker–Volgenant) with Dijkstra over a sparse
//! cost, written here: the crates at hand (`pathfinding`'s Kuhn–Munkres, `lsap`) take a
//! dense matrix, which at 16384 lights per frame is 2 GiB. The tests check it against
//! `pathfinding`'s dense Kuhn–Munkres and against brute force.

/// Quantisation steps for the largest allowed cost.
const STEPS: i64 = 1_000_000;

/// A cost that may be paid: finite and not negative.
fn allowed(c: f64) -> bool {
    c.is_finite() && c >= 0.0
}

/// The most allowed pairs a sparse assignment takes: 33.5 million, about 400 MB.
pub const MAX_PAIRS: usize = 1 << 25;

/// A sparse cost: for each row, its allowed columns with their costs (the other pairs are
/// forbidden), rows stored one after the other.
#[derive(Debug, Clone, Default)]
pub struct SparseCost {
    cols: usize,
    starts: Vec<usize>,
    entries: Vec<(u32, f64)>,
}

impl SparseCost {
    /// An empty cost over `cols` columns; add rows in order with [`SparseCost::push_row`].
    #[must_use]
    pub fn new(cols: usize) -> Self {
        SparseCost {
            cols,
            starts: vec![0],
            entries: Vec::new(),
        }
    }

    /// Adds the next row: its allowed (column, cost) pairs. Costs that are not finite or
    /// are negative are left out (forbidden). Err once more than [`MAX_PAIRS`] are held.
    ///
    /// # Errors
    ///
    /// Err(count) once the cost holds more than [`MAX_PAIRS`] pairs.
    pub fn push_row(&mut self, pairs: impl IntoIterator<Item = (usize, f64)>) -> Result<(), usize> {
        for (j, c) in pairs {
            if j < self.cols && allowed(c) {
                self.entries.push((j as u32, c));
            }
        }
        if self.entries.len() > MAX_PAIRS {
            return Err(self.entries.len());
        }
        self.starts.push(self.entries.len());
        Ok(())
    }

    #[must_use]
    pub fn rows(&self) -> usize {
        self.starts.len() - 1
    }
}

/// For each row of a sparse cost, the column it is assigned to, or None: as many allowed
/// pairs as possible, then the least total cost. Solved by shortest augmenting paths
/// (Jonker–Volgenant, with Dijkstra over the allowed pairs only): memory is O(rows +
/// columns + allowed pairs), not O(rows × columns). Each row also has a private
/// "unmatched" column at the forbidden cost, so the result is the dense Kuhn–Munkres
/// optimum in the same quantised arithmetic. Ties are broken by column index, so the
/// result is deterministic.
pub fn assign_sparse(cost: &SparseCost) -> Vec<Option<usize>> {
    let (rows, cols) = (cost.rows(), cost.cols);
    let max = cost.entries.iter().map(|e| e.1).fold(0.0f64, f64::max);
    let scale = if max > 0.0 { STEPS as f64 / max } else { 0.0 };
    let forbidden = STEPS * (rows.min(cols) as i64 + 1);
    // Columns 0..cols are real, cols + i is row i's "unmatched" column.
    let n_cols = cols + rows;
    // Costs quantised once: each row's entries are read at every relaxation.
    let quantised: Vec<(usize, i64)> = cost
        .entries
        .iter()
        .map(|&(j, c)| (j as usize, (c * scale).round() as i64))
        .collect();
    let edges = |i: usize| {
        quantised[cost.starts[i]..cost.starts[i + 1]]
            .iter()
            .copied()
            .chain(std::iter::once((cols + i, forbidden)))
    };
    let mut v = vec![0i64; n_cols];
    let mut row_of: Vec<Option<usize>> = vec![None; n_cols];
    let mut col_of: Vec<usize> = vec![usize::MAX; rows];
    let mut search = Search {
        dist: vec![i64::MAX; n_cols],
        pred: vec![usize::MAX; n_cols],
        done: vec![false; n_cols],
        touched: Vec::new(),
        heap: std::collections::BinaryHeap::new(),
    };
    for r in 0..rows {
        // Dijkstra from row r over reduced costs c(i, j) − u_i − v_j ≥ 0, where a matched
        // row's u_i makes its own pair tight.
        search.relax(edges(r), r, 0, 0, &v);
        let mut scanned: Vec<usize> = Vec::new();
        let sink = loop {
            let Some(std::cmp::Reverse((d, j))) = search.heap.pop() else {
                break None;
            };
            if search.done[j] || d > search.dist[j] {
                continue;
            }
            search.done[j] = true;
            scanned.push(j);
            match row_of[j] {
                None => break Some(j),
                Some(i) => {
                    let own = col_of[i];
                    let u = edges(i).find(|e| e.0 == own).map_or(0, |e| e.1) - v[own];
                    search.relax(edges(i), i, d, u, &v);
                }
            }
        };
        // Row r's own "unmatched" column is always reachable, so a sink is found.
        if let Some(sink) = sink {
            let d_sink = search.dist[sink];
            for &j in &scanned {
                v[j] += search.dist[j] - d_sink;
            }
            let mut j = sink;
            loop {
                let i = search.pred[j];
                row_of[j] = Some(i);
                let previous = std::mem::replace(&mut col_of[i], j);
                if i == r {
                    break;
                }
                j = previous;
            }
        }
        search.reset();
    }
    col_of
        .into_iter()
        .map(|j| (j < cols).then_some(j))
        .collect()
}

/// Dijkstra's state over the columns, reset after each row by what it touched.
struct Search {
    dist: Vec<i64>,
    pred: Vec<usize>,
    done: Vec<bool>,
    touched: Vec<usize>,
    heap: std::collections::BinaryHeap<std::cmp::Reverse<(i64, usize)>>,
}

impl Search {
    /// Offers the columns of row `i`'s `edges`, reached at distance `base` through a row
    /// whose dual is `u`.
    fn relax(
        &mut self,
        edges: impl Iterator<Item = (usize, i64)>,
        i: usize,
        base: i64,
        u: i64,
        v: &[i64],
    ) {
        for (j, c) in edges {
            let d = base + c - u - v[j];
            if !self.done[j] && d < self.dist[j] {
                if self.dist[j] == i64::MAX {
                    self.touched.push(j);
                }
                self.dist[j] = d;
                self.pred[j] = i;
                self.heap.push(std::cmp::Reverse((d, j)));
            }
        }
    }

    fn reset(&mut self) {
        for &j in &self.touched {
            self.dist[j] = i64::MAX;
            self.done[j] = false;
        }
        self.touched.clear();
        self.heap.clear();
    }
}

/// Total cost of the allowed pairs of an assignment, and how many there are.
#[must_use]
#[cfg(test)]
pub fn assignment_cost(cost: &[f64], cols: usize, assignment: &[Option<usize>]) -> (usize, f64) {
    assignment
        .iter()
        .enumerate()
        .filter_map(|(i, j)| j.map(|j| cost[i * cols + j]))
        .fold((0, 0.0), |(n, s), c| (n + 1, s + c))
}

#[cfg(test)]
mod tests {
    use super::*;
    use pathfinding::prelude::{kuhn_munkres_min, Matrix};

    /// For each row of the `rows × cols` row-major `cost`, the column it is assigned to, or
    /// None. A pair whose cost is not finite (use `f64::INFINITY`) is forbidden, and so are
    /// negative costs (costs are distances).
    pub fn assign(cost: &[f64], rows: usize, cols: usize) -> Vec<Option<usize>> {
        if rows == 0 || cols == 0 || cost.len() != rows * cols {
            return vec![None; rows];
        }
        let max = cost
            .iter()
            .copied()
            .filter(|&c| allowed(c))
            .fold(0.0f64, f64::max);
        assign_quantised(cost, rows, cols, max)
    }

    /// [`assign`] with costs quantised so that `max` is [`STEPS`] steps.
    fn assign_quantised(cost: &[f64], rows: usize, cols: usize, max: f64) -> Vec<Option<usize>> {
        if !cost.iter().any(|&c| allowed(c)) {
            return vec![None; rows];
        }
        let scale = if max > 0.0 { STEPS as f64 / max } else { 0.0 };
        let n = rows.min(cols) as i64;
        let forbidden = STEPS * (n + 1);
        let q = |c: f64| -> i64 {
            if allowed(c) {
                (c * scale).round() as i64
            } else {
                forbidden
            }
        };
        // The solver wants rows ≤ columns: transpose otherwise.
        let transpose = rows > cols;
        let (r, c) = if transpose {
            (cols, rows)
        } else {
            (rows, cols)
        };
        let values: Vec<i64> = (0..r)
            .flat_map(|i| (0..c).map(move |j| (i, j)))
            .map(|(i, j)| {
                if transpose {
                    q(cost[j * cols + i])
                } else {
                    q(cost[i * cols + j])
                }
            })
            .collect();
        let Ok(matrix) = Matrix::from_vec(r, c, values) else {
            return vec![None; rows];
        };
        let (_, columns) = kuhn_munkres_min(&matrix);
        let mut out = vec![None; rows];
        for (i, &j) in columns.iter().enumerate() {
            let (row, col) = if transpose { (j, i) } else { (i, j) };
            if allowed(cost[row * cols + col]) {
                out[row] = Some(col);
            }
        }
        out
    }

    /// Uniform numbers in [0, 1) from a xorshift generator.
    fn uniform(mut state: u64) -> impl FnMut() -> f64 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Best (most allowed pairs, then least cost) over every injective map of the smaller
    /// side into the larger one.
    fn brute_force(cost: &[f64], rows: usize, cols: usize) -> (usize, f64) {
        fn go(
            cost: &[f64],
            rows: usize,
            cols: usize,
            i: usize,
            used: &mut Vec<bool>,
            acc: (usize, f64),
            best: &mut (usize, f64),
        ) {
            if i == rows {
                if acc.0 > best.0 || (acc.0 == best.0 && acc.1 < best.1) {
                    *best = acc;
                }
                return;
            }
            // Row i may also stay unmatched (only useful when rows > cols or forbidden).
            go(cost, rows, cols, i + 1, used, acc, best);
            for j in 0..cols {
                let c = cost[i * cols + j];
                if !used[j] && c.is_finite() {
                    used[j] = true;
                    go(cost, rows, cols, i + 1, used, (acc.0 + 1, acc.1 + c), best);
                    used[j] = false;
                }
            }
        }
        let mut best = (0, f64::INFINITY);
        go(
            cost,
            rows,
            cols,
            0,
            &mut vec![false; cols],
            (0, 0.0),
            &mut best,
        );
        if best.0 == 0 {
            best.1 = 0.0;
        }
        best
    }

    #[test]
    fn matches_brute_force_on_random_matrices() {
        let mut rnd = uniform(0x2545F4914F6CDD1D);
        for trial in 0..300 {
            let rows = 1 + trial % 6;
            let cols = 1 + (trial / 6) % 6;
            let cost: Vec<f64> = (0..rows * cols)
                .map(|_| {
                    let v = rnd();
                    if trial % 3 == 0 && v < 0.25 {
                        f64::INFINITY
                    } else if trial % 5 == 0 && v < 0.1 {
                        f64::NAN
                    } else {
                        v * 10.0
                    }
                })
                .collect();
            let a = assign(&cost, rows, cols);
            let mut seen = vec![false; cols];
            for j in a.iter().flatten() {
                assert!(!seen[*j], "a column used twice");
                seen[*j] = true;
            }
            let (n, total) = assignment_cost(&cost, cols, &a);
            let (bn, btotal) = brute_force(&cost, rows, cols);
            assert_eq!(n, bn, "trial {trial}: {rows}×{cols} pairs");
            // Quantisation to 1e-6 of the largest cost per pair bounds the difference.
            assert!(
                (total - btotal).abs() <= 1e-5 * 10.0 * rows.min(cols) as f64,
                "trial {trial}: {total} vs {btotal}"
            );
        }
    }

    /// The sparse solve equals the dense one: the same number of allowed pairs and the
    /// same total, over sparse and dense random costs, square and rectangular.
    #[test]
    fn sparse_gives_the_dense_optimum() {
        let mut rnd = uniform(0x9E3779B97F4A7C15);
        for trial in 0..400 {
            let (rows, cols) = (1 + trial % 23, 1 + (trial * 7) % 19);
            let density = [0.05, 0.15, 0.5, 1.0][trial % 4];
            let cost: Vec<f64> = (0..rows * cols)
                .map(|_| {
                    let v = rnd();
                    if v > density {
                        f64::INFINITY
                    } else {
                        // Few distinct values, so that ties occur.
                        (v * 40.0).round() / 4.0
                    }
                })
                .collect();
            let mut sparse = SparseCost::new(cols);
            for i in 0..rows {
                sparse
                    .push_row((0..cols).map(|j| (j, cost[i * cols + j])))
                    .unwrap();
            }
            let dense = assign(&cost, rows, cols);
            let fast = assign_sparse(&sparse);
            let mut seen = vec![false; cols];
            for j in fast.iter().flatten() {
                assert!(!seen[*j], "a column used twice");
                seen[*j] = true;
            }
            let (dn, dt) = assignment_cost(&cost, cols, &dense);
            let (sn, st) = assignment_cost(&cost, cols, &fast);
            assert_eq!(dn, sn, "trial {trial}: {rows}×{cols}");
            assert!((dt - st).abs() < 1e-9, "trial {trial}: {dt} vs {st}");
        }
        // A row whose only column is better given to another row stays unmatched.
        let mut c = SparseCost::new(1);
        c.push_row([(0, 10.0)]).unwrap();
        c.push_row([(0, 1.0)]).unwrap();
        assert_eq!(assign_sparse(&c), vec![None, Some(0)]);
    }

    #[test]
    fn empty_and_all_forbidden() {
        assert!(assign(&[], 0, 3).is_empty());
        assert_eq!(assign(&[], 2, 0), vec![None, None]);
        assert_eq!(assign(&[f64::INFINITY; 4], 2, 2), vec![None, None]);
        assert_eq!(assign(&[f64::NAN, 1.0], 1, 2), vec![Some(1)]);
    }
}
