//! Optimal rectangular linear assignment (minimum total cost) for `f64` costs.
//!
//! The algorithm is the shortest augmenting path method of Jonker–Volgenant as written out by
//! Crouse (*On implementing 2D rectangular assignment algorithms*, IEEE TAES 52(4), 2016,
//! pp. 1685–1686): one row at a time is added to the matching along a shortest path in the
//! reduced costs `c(i, j) − u(i) − v(j)`, then the duals `u`, `v` are updated. It runs in
//! O(r²·c) for r ≤ c.
//!
//! Every reference this module is checked against (py-motmetrics' scipy solver, TrackEval)
//! calls scipy's `linear_sum_assignment`, which implements the same pseudocode
//! (`scipy/optimize/rectangular_lsap/rectangular_lsap.cpp`, scipy 1.16.3). The scan order here
//! is the same as scipy's — a tall matrix is transposed first, columns are scanned from the
//! last to the first, and among equally short paths one that ends at a free column wins — so
//! that where several assignments have the same cost the same one is returned (a constant
//! matrix gives the identity, as in scipy).

use crate::error::{Error, Result};

const NONE: usize = usize::MAX;

/// The largest cost magnitude [`linear_sum_assignment`] accepts: far enough from `f64::MAX`
/// that the sums along augmenting paths never overflow.
pub const MAX_COST: f64 = 1e100;

/// Minimum-cost assignment of a `rows × cols` cost matrix stored row-major in `cost`:
/// `min(rows, cols)` pairs `(row, col)`, sorted by row, each row and each column at most once.
///
/// Every entry must be finite, of magnitude at most [`MAX_COST`] so that no path length
/// overflows (a pair that must not be chosen is given a large finite cost by the caller, as
/// py-motmetrics does). An empty matrix gives no pairs.
///
/// ```
/// use ardet_eval::tracking::linear_sum_assignment;
///
/// // 2 workers, 3 jobs.
/// let cost = [4.0, 1.0, 3.0,
///             2.0, 0.0, 5.0];
/// assert_eq!(linear_sum_assignment(2, 3, &cost)?, vec![(0, 1), (1, 0)]);
/// # Ok::<(), ardet_eval::Error>(())
/// ```
///
/// # Errors
/// [`Error::Tracking`] when `cost.len() != rows * cols` or an entry is NaN, infinite or larger
/// in magnitude than [`MAX_COST`].
pub fn linear_sum_assignment(
    rows: usize,
    cols: usize,
    cost: &[f64],
) -> Result<Vec<(usize, usize)>> {
    let mut solver = AssignmentSolver::default();
    Ok(solver.solve(rows, cols, cost)?.to_vec())
}

/// [`linear_sum_assignment`] with its working memory kept between calls, for the per-frame
/// loops of the tracking metrics.
#[derive(Debug, Clone, Default)]
pub struct AssignmentSolver {
    /// The (possibly transposed) cost matrix, `nr × nc` with `nr ≤ nc`.
    cost: Vec<f64>,
    u: Vec<f64>,
    v: Vec<f64>,
    shortest: Vec<f64>,
    path: Vec<usize>,
    col4row: Vec<usize>,
    row4col: Vec<usize>,
    seen_row: Vec<bool>,
    seen_col: Vec<bool>,
    remaining: Vec<usize>,
    pairs: Vec<(usize, usize)>,
}

impl AssignmentSolver {
    /// Solves like [`linear_sum_assignment`]; the pairs borrow the solver until the next call.
    ///
    /// # Errors
    /// As [`linear_sum_assignment`].
    pub fn solve(&mut self, rows: usize, cols: usize, cost: &[f64]) -> Result<&[(usize, usize)]> {
        if rows.checked_mul(cols) != Some(cost.len()) {
            return Err(Error::Tracking {
                field: "cost".into(),
                message: format!("{} entries for a {rows}x{cols} matrix", cost.len()),
            });
        }
        if let Some(k) = cost
            .iter()
            .position(|c| !c.is_finite() || c.abs() > MAX_COST)
        {
            return Err(Error::Tracking {
                field: format!("cost[{}][{}]", k / cols, k % cols),
                message: format!("{} is not finite or exceeds {MAX_COST:e}", cost[k]),
            });
        }
        self.pairs.clear();
        if rows == 0 || cols == 0 {
            return Ok(&self.pairs);
        }
        // A tall matrix is solved transposed, so that every row is assigned.
        let transpose = cols < rows;
        let (nr, nc) = if transpose {
            (cols, rows)
        } else {
            (rows, cols)
        };
        self.cost.clear();
        if transpose {
            self.cost
                .extend((0..nr).flat_map(|j| (0..nc).map(move |i| cost[i * cols + j])));
        } else {
            self.cost.extend_from_slice(cost);
        }
        self.solve_wide(nr, nc);
        if transpose {
            // Row `j` of the transposed problem is original column `j`.
            self.pairs
                .extend(self.col4row.iter().enumerate().map(|(j, &i)| (i, j)));
            self.pairs.sort_unstable();
        } else {
            self.pairs.extend(self.col4row.iter().copied().enumerate());
        }
        Ok(&self.pairs)
    }

    /// Crouse's algorithm on `self.cost` (`nr × nc`, `nr ≤ nc`, finite): fills `col4row`.
    fn solve_wide(&mut self, nr: usize, nc: usize) {
        reset(&mut self.u, nr, 0.0);
        reset(&mut self.v, nc, 0.0);
        reset(&mut self.shortest, nc, f64::INFINITY);
        reset(&mut self.path, nc, NONE);
        reset(&mut self.col4row, nr, NONE);
        reset(&mut self.row4col, nc, NONE);
        reset(&mut self.seen_row, nr, false);
        reset(&mut self.seen_col, nc, false);
        reset(&mut self.remaining, nc, 0);
        for cur_row in 0..nr {
            let (sink, min_val) = self.augmenting_path(nc, cur_row);
            // Dual update.
            self.u[cur_row] += min_val;
            for i in 0..nr {
                if self.seen_row[i] && i != cur_row {
                    self.u[i] += min_val - self.shortest[self.col4row[i]];
                }
            }
            for j in 0..nc {
                if self.seen_col[j] {
                    self.v[j] -= min_val - self.shortest[j];
                }
            }
            // Augment along the path back to `cur_row`.
            let mut j = sink;
            loop {
                let i = self.path[j];
                self.row4col[j] = i;
                std::mem::swap(&mut self.col4row[i], &mut j);
                if i == cur_row {
                    break;
                }
            }
        }
    }

    /// The shortest augmenting path from row `start` to a free column: (the sink column, the
    /// path's length). Always exists for finite costs and `nr ≤ nc`.
    fn augmenting_path(&mut self, nc: usize, start: usize) -> (usize, f64) {
        let mut min_val = 0.0;
        let mut num_remaining = nc;
        // Reverse order: a constant matrix gives the identity (as scipy, its issue #11602).
        for (it, r) in self.remaining.iter_mut().enumerate() {
            *r = nc - it - 1;
        }
        self.seen_row.fill(false);
        self.seen_col.fill(false);
        self.shortest.fill(f64::INFINITY);
        let mut i = start;
        loop {
            let mut index = 0;
            let mut lowest = f64::INFINITY;
            self.seen_row[i] = true;
            for it in 0..num_remaining {
                let j = self.remaining[it];
                let r = min_val + self.cost[i * nc + j] - self.u[i] - self.v[j];
                if r < self.shortest[j] {
                    self.path[j] = i;
                    self.shortest[j] = r;
                }
                // Among equally short paths prefer one that reaches a free column.
                if self.shortest[j] < lowest
                    || (self.shortest[j] == lowest && self.row4col[j] == NONE)
                {
                    lowest = self.shortest[j];
                    index = it;
                }
            }
            min_val = lowest;
            let j = self.remaining[index];
            self.seen_col[j] = true;
            num_remaining -= 1;
            self.remaining[index] = self.remaining[num_remaining];
            if self.row4col[j] == NONE {
                return (j, min_val);
            }
            i = self.row4col[j];
        }
    }
}

fn reset<T: Copy>(v: &mut Vec<T>, n: usize, value: T) {
    v.clear();
    v.resize(n, value);
}
