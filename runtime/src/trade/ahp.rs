//! Decision analysis of the lunar rover trade (the thesis's ch. 7-8): row normalisation of the
//! figures of merit, the analytic hierarchy process on pairwise matrices, and the final score.
//!
//! # Row normalisation (Tables 7.2, 7.4, 7.6, 8.2)
//!
//! For each criterion (one row, one value per architecture) the values are first given one
//! polarity, *higher is better*: a lower-is-better value `x` (power, acceleration RMS, error,
//! radius, mass) becomes `1/x`; a higher-is-better one (speed) stays. The thesis's text words
//! this the other way round; its tables follow the rule stated here (e.g. Table 7.2's
//! acceleration row 0.27/0.25/0.28/0.20 is `(1/0.67, 1/0.72, 1/0.65, 1/0.90)` normalised).
//! Each row is then divided by its sum, the columns are summed into one total per architecture,
//! and the totals are scaled so the best is 10 (the thesis's "Sum/10" row).
//!
//! # AHP (Tables 7.9-7.13)
//!
//! A pairwise matrix `A` (row i compared with column j, Saaty's 1-9 scale; `a_ji = 1/a_ij` for
//! a consistent judge) is normalised by its column sums, `N_ij = a_ij / Σ_k a_kj`; the row sums
//! `s_i = Σ_j N_ij` (n times the priority vector) are the thesis's "sum row", scaled to 10 for
//! "norm/10". The complexity figure of merit is the sum of the four matrices' row sums
//! (Table 7.13). Saaty's consistency ratio `CR = (λ_max − n)/((n − 1)·RI)` (RI = 0.90 for n = 4)
//! is reported with every matrix, and so is every entry that is not the reciprocal of its
//! mirror — the thesis's Tables 7.11 and 7.12 each hold one.
//!
//! # Final level (Tables 8.1-8.2)
//!
//! Each DRM's column totals, the reciprocal mass and the total complexity (higher: simpler) form
//! the rows of Table 8.1; they are row-normalised again, optionally weighted (the thesis weighs
//! all rows equally), summed per architecture and scaled so the best is 10.

use serde::Deserialize;

/// Which way a criterion is better.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Polarity {
    /// A higher value is better (used as is).
    Higher,
    /// A lower value is better (its reciprocal is used).
    Lower,
}

/// One normalised table: the normalised rows, the column totals and the 0-10 scores.
#[derive(Clone, Debug, PartialEq)]
pub struct Normalised {
    /// Row-normalised values (each row sums to 1).
    pub rows: Vec<Vec<f64>>,
    /// Column totals.
    pub totals: Vec<f64>,
    /// Totals scaled so the largest is 10.
    pub scores: Vec<f64>,
}

/// Scales `v` so its largest entry is 10.
pub fn scale_to_ten(v: &[f64]) -> Vec<f64> {
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    v.iter().map(|x| 10.0 * x / max).collect()
}

/// Row normalisation of `rows` (values, polarity, weight) as in the module docs. A value that
/// is not finite and positive where a reciprocal is taken is an error naming the row.
pub fn normalise(rows: &[(&str, &[f64], Polarity, f64)]) -> Result<Normalised, String> {
    let n = rows.first().map_or(0, |r| r.1.len());
    let mut out = Vec::with_capacity(rows.len());
    let mut totals = vec![0.0; n];
    for (name, values, polarity, weight) in rows {
        if values.len() != n {
            return Err(format!(
                "criterion `{name}` has {} values, expected {n}",
                values.len()
            ));
        }
        let oriented: Vec<f64> = match polarity {
            Polarity::Higher => values.to_vec(),
            Polarity::Lower => values.iter().map(|x| 1.0 / x).collect(),
        };
        if let Some(bad) = values.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
            return Err(format!(
                "criterion `{name}`: value {bad} must be finite and > 0 to be normalised"
            ));
        }
        let sum: f64 = oriented.iter().sum();
        let row: Vec<f64> = oriented.iter().map(|x| x / sum).collect();
        for (t, r) in totals.iter_mut().zip(&row) {
            *t += weight * r;
        }
        out.push(row);
    }
    Ok(Normalised {
        scores: scale_to_ten(&totals),
        rows: out,
        totals,
    })
}

/// The AHP of one pairwise matrix.
#[derive(Clone, Debug, PartialEq)]
pub struct Pairwise {
    /// Column sums of the matrix.
    pub column_sums: Vec<f64>,
    /// The column-normalised matrix.
    pub normalised: Vec<Vec<f64>>,
    /// Row sums of the normalised matrix (the thesis's "sum row").
    pub row_sums: Vec<f64>,
    /// Row sums scaled so the largest is 10 ("norm/10").
    pub scores: Vec<f64>,
    /// Principal eigenvalue λ_max.
    pub lambda_max: f64,
    /// Saaty's consistency ratio (NaN for n ≤ 2).
    pub consistency_ratio: f64,
    /// Entries (i, j) with `a_ij·a_ji ≠ 1` (not reciprocal), i < j.
    pub not_reciprocal: Vec<(usize, usize)>,
}

/// Saaty's random consistency index for n = 1..10.
const RANDOM_INDEX: [f64; 10] = [0.0, 0.0, 0.58, 0.90, 1.12, 1.24, 1.32, 1.41, 1.45, 1.49];

/// AHP of the square matrix `a` (see the module docs).
pub fn pairwise(a: &[Vec<f64>]) -> Result<Pairwise, String> {
    let n = a.len();
    if n == 0 || a.iter().any(|r| r.len() != n) {
        return Err(format!("pairwise matrix must be square, got {n} rows"));
    }
    for (i, row) in a.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            if !(v.is_finite() && *v > 0.0) {
                return Err(format!(
                    "pairwise entry [{}][{}] = {v} must be finite and > 0",
                    i + 1,
                    j + 1
                ));
            }
        }
    }
    let column_sums: Vec<f64> = (0..n).map(|j| (0..n).map(|i| a[i][j]).sum()).collect();
    let normalised: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| a[i][j] / column_sums[j]).collect())
        .collect();
    let row_sums: Vec<f64> = normalised.iter().map(|r| r.iter().sum()).collect();
    // λ_max by power iteration from the row-sum priorities.
    let mut w: Vec<f64> = row_sums.iter().map(|x| x / n as f64).collect();
    let mut lambda = n as f64;
    for _ in 0..200 {
        let aw: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| a[i][j] * w[j]).sum())
            .collect();
        let s: f64 = aw.iter().sum();
        lambda = s / w.iter().sum::<f64>();
        w = aw.iter().map(|x| x / s).collect();
    }
    let ri = RANDOM_INDEX.get(n - 1).copied().unwrap_or(1.49);
    let consistency_ratio = if n > 2 {
        (lambda - n as f64) / ((n as f64 - 1.0) * ri)
    } else {
        f64::NAN
    };
    let mut not_reciprocal = Vec::new();
    #[allow(clippy::needless_range_loop)] // (i, j) and (j, i) index the same matrix
    for i in 0..n {
        for j in i + 1..n {
            // Entries printed to two decimals (0.33 for 1/3) count as reciprocal within 1%.
            if (a[i][j] * a[j][i] - 1.0).abs() > 0.01 {
                not_reciprocal.push((i, j));
            }
        }
    }
    Ok(Pairwise {
        column_sums,
        scores: scale_to_ten(&row_sums),
        normalised,
        row_sums,
        lambda_max: lambda,
        consistency_ratio,
        not_reciprocal,
    })
}
