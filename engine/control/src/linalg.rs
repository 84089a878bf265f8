//! Small dense linear algebra on the stack (Cholesky, Gaussian elimination on the leading block
//! of a fixed-size array) for the active-set paths (`qp.rs`, `cone_set/`), and the fixed-pattern
//! CSC matrix clarabel's `P` and `A` are written through (`qp.rs`). Allocation-free except
//! [`Pattern::new`] (once, at construction).

use clarabel::algebra::CscMatrix;

/// A CSC matrix with a fixed pattern and an index table to write values by (row, column).
pub(crate) struct Pattern {
    pub(crate) matrix: CscMatrix<f64>,
    index: Vec<Option<usize>>,
    pub(crate) rows: usize,
}

impl Pattern {
    pub(crate) fn new(rows: usize, cols: usize, entries: &[(usize, usize)]) -> Self {
        let mut by_col: Vec<Vec<usize>> = vec![Vec::new(); cols];
        for &(r, c) in entries {
            by_col[c].push(r);
        }
        let mut colptr = vec![0];
        let mut rowval = Vec::new();
        let mut index = vec![None; rows * cols];
        for (c, rs) in by_col.iter_mut().enumerate() {
            rs.sort_unstable();
            rs.dedup();
            for &r in rs.iter() {
                index[c * rows + r] = Some(rowval.len());
                rowval.push(r);
            }
            colptr.push(rowval.len());
        }
        let nz = rowval.len();
        Self {
            matrix: CscMatrix::new(rows, cols, colptr, rowval, vec![0.0; nz]),
            index,
            rows,
        }
    }
    /// The value at (r, c); zero outside the pattern.
    #[inline]
    pub(crate) fn get(&self, r: usize, c: usize) -> f64 {
        self.index[c * self.rows + r].map_or(0.0, |i| self.matrix.nzval[i])
    }
    #[inline]
    pub(crate) fn set(&mut self, r: usize, c: usize, v: f64) {
        if let Some(i) = self.index[c * self.rows + r] {
            self.matrix.nzval[i] = v;
        }
    }
}

/// Cholesky factor in place of the lower triangle of the leading `m x m` block of an `N x N`
/// array; false when not positive definite (dependent rows).
pub(crate) fn chol_factor_n<const N: usize>(k: &mut [[f64; N]; N], m: usize) -> bool {
    chol_factor_n_by::<N>(k, m, false)
}

/// [`chol_factor_n`] with the pivot test relative to each row's own diagonal (`row_relative`):
/// a row is dependent when less than 1e-12 of its own squared norm (in the matrix's metric) lies
/// outside the span of the rows before it, whatever the scale of the others (rows of very
/// different scales: the base speed cone's row is `dt` times the acceleration cone's).
pub(crate) fn chol_factor_n_by<const N: usize>(
    k: &mut [[f64; N]; N],
    m: usize,
    row_relative: bool,
) -> bool {
    let scale = (0..m)
        .map(|i| k[i][i].abs())
        .fold(0.0, f64::max)
        .max(1e-300);
    for j in 0..m {
        let mut d = k[j][j];
        let own = if row_relative {
            k[j][j].abs().max(1e-300)
        } else {
            scale
        };
        for q in 0..j {
            d -= k[j][q] * k[j][q];
        }
        if d.is_nan() || d <= 1e-12 * own {
            return false;
        }
        let d = d.sqrt();
        k[j][j] = d;
        for i in j + 1..m {
            let mut v = k[i][j];
            for q in 0..j {
                v -= k[i][q] * k[j][q];
            }
            k[i][j] = v / d;
        }
    }
    true
}

/// Solve `L L^T v = rhs` in place with the factor of [`chol_factor_n`].
pub(crate) fn chol_solve_n<const N: usize>(l: &[[f64; N]; N], rhs: &mut [f64; N], m: usize) {
    for i in 0..m {
        let mut v = rhs[i];
        for q in 0..i {
            v -= l[i][q] * rhs[q];
        }
        rhs[i] = v / l[i][i];
    }
    for i in (0..m).rev() {
        let mut v = rhs[i];
        for q in i + 1..m {
            v -= l[q][i] * rhs[q];
        }
        rhs[i] = v / l[i][i];
    }
}

/// Gaussian elimination with partial pivoting on the leading `m x m` block .
pub(crate) fn gauss_solve<const N: usize>(
    a: &mut [[f64; N]; N],
    b: &mut [f64; N],
    m: usize,
) -> bool {
    for col in 0..m {
        let piv = (col..m)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        if a[piv][col].is_nan() || a[piv][col].abs() <= 1e-300 {
            return false;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for r in col + 1..m {
            let f = a[r][col] / a[col][col];
            for c in col..m {
                a[r][c] -= f * a[col][c];
            }
            b[r] -= f * b[col];
        }
    }
    for r in (0..m).rev() {
        let mut v = b[r];
        for c in r + 1..m {
            v -= a[r][c] * b[c];
        }
        b[r] = v / a[r][r];
    }
    b.iter().take(m).all(|v| v.is_finite())
}

/// Solve `K v = rhs` in place for the leading `m x m` block of an SPD `K` (Cholesky); false when
/// `K` is not positive definite (the active rows are dependent).
pub(crate) fn cholesky_solve<const N: usize>(
    k: &mut [[f64; N]; N],
    rhs: &mut [f64; N],
    m: usize,
) -> bool {
    if !chol_factor_n(k, m) {
        return false;
    }
    chol_solve_n(k, rhs, m);
    true
}

#[cfg(test)]
mod tests {
    use super::chol_factor_n_by;

    /// Two independent rows of scales 1 and 1e-7 (a Gram matrix diag(1, 1e-14)): dependent by the
    /// test relative to the largest diagonal, independent by the row-relative one; a truly
    /// dependent pair is dependent by both.
    #[test]
    fn the_row_relative_test_sees_small_independent_rows() {
        let small = [[1.0, 0.0], [0.0, 1e-14]];
        assert!(!chol_factor_n_by::<2>(&mut small.clone(), 2, false));
        assert!(chol_factor_n_by::<2>(&mut small.clone(), 2, true));
        let dependent = [[1.0, 1e-7], [1e-7, 1e-14]];
        assert!(!chol_factor_n_by::<2>(&mut dependent.clone(), 2, true));
        assert!(!chol_factor_n_by::<2>(&mut dependent.clone(), 2, false));
    }
}
