//! Optimal assignment between two sets (Kuhn–Munkres, the `pathfinding` crate), with
//! forbidden pairs.
//!
//! Costs are quantised to integers before the solver sees them, so it works in exact
//! arithmetic (deterministic, and no NaN or infinity can reach it: those are forbidden
//! pairs). A forbidden pair costs more than every allowed pair of any assignment together,
//! so the result first has as many allowed pairs as possible, then the least total cost.

use pathfinding::prelude::{kuhn_munkres_min, Matrix};

/// Quantisation steps for the largest allowed cost.
const STEPS: i64 = 1_000_000;

/// For each row of the `rows × cols` row-major `cost`, the column it is assigned to, or
/// None. A pair whose cost is not finite (use `f64::INFINITY`) is forbidden, and so are
/// negative costs (costs are distances).
pub fn assign(cost: &[f64], rows: usize, cols: usize) -> Vec<Option<usize>> {
    if rows == 0 || cols == 0 || cost.len() != rows * cols {
        return vec![None; rows];
    }
    let allowed = |c: f64| c.is_finite() && c >= 0.0;
    let max = cost
        .iter()
        .copied()
        .filter(|&c| allowed(c))
        .fold(0.0f64, f64::max);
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

/// Total cost of the allowed pairs of an assignment, and how many there are.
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
        let mut state = 0x2545F4914F6CDD1Du64;
        let mut rnd = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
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

    #[test]
    fn empty_and_all_forbidden() {
        assert!(assign(&[], 0, 3).is_empty());
        assert_eq!(assign(&[], 2, 0), vec![None, None]);
        assert_eq!(assign(&[f64::INFINITY; 4], 2, 2), vec![None, None]);
        assert_eq!(assign(&[f64::NAN, 1.0], 1, 2), vec![Some(1)]);
    }
}
