//! The mip chain of a lat-long probe: level 0 is the probe; each next level halves
//! each side (w → max(1, ⌊w/2⌋), as a GPU mip chain of that texture has it) and every
//! texel of it is the solid-angle-weighted average of the texels of the level above
//! that it covers.
//!
//! Texel (row, col) of a w × h level covers u ∈ [col/w, (col+1)/w), v ∈ [row/h,
//! (row+1)/h) of the one convention (levels need not stay 2:1). A source texel that a
//! destination texel covers only in part (odd sizes) counts with the part it covers:
//! weight = (u-overlap) × (cos θ_lo − cos θ_hi of the θ-overlap), which is the overlap's
//! solid angle over 2π. For even sizes that is exactly the 2 × 2 box with solid-angle
//! weights (the two rows of a pair have different solid angles). The weights of a
//! level partition the sphere, so every level has the probe's integral Σ L·Ω.

use std::f64::consts::PI;

/// One level: (width, height, RGBA row-major with alpha 1).
pub type MipLevel = (usize, usize, Vec<[f32; 4]>);

/// Level after `level`; `None` when it is 1 × 1.
pub(crate) fn next_level(level: &MipLevel) -> Option<MipLevel> {
    let (w, h, texels) = (level.0, level.1, &level.2);
    if w == 1 && h == 1 {
        return None;
    }
    let (w2, h2) = ((w / 2).max(1), (h / 2).max(1));
    let col_weights = overlaps(w, w2, |a, b| b - a);
    // θ = π v; the weight of a θ-interval is cos a − cos b, written without cancellation.
    let row_weights = overlaps(h, h2, |a, b| {
        let (a, b) = (PI * a, PI * b);
        2.0 * ((a + b) / 2.0).sin() * ((b - a) / 2.0).sin()
    });
    let mut out = Vec::with_capacity(w2 * h2);
    for row_parts in &row_weights {
        for col_parts in &col_weights {
            let mut sum = [0.0f64; 3];
            let mut weight_sum = 0.0;
            for &(row, wr) in row_parts {
                for &(col, wc) in col_parts {
                    let wgt = wr * wc;
                    let t = texels[row * w + col];
                    for c in 0..3 {
                        sum[c] += wgt * t[c] as f64;
                    }
                    weight_sum += wgt;
                }
            }
            let avg = sum.map(|s| if weight_sum > 0.0 { s / weight_sum } else { 0.0 });
            out.push([avg[0] as f32, avg[1] as f32, avg[2] as f32, 1.0]);
        }
    }
    Some((w2, h2, out))
}

/// For each of the `m` destination cells of [0, 1], the source cells (of `n`) it
/// overlaps with the measure of the overlap; `measure(a, b)` of an interval in [0, 1].
fn overlaps(n: usize, m: usize, measure: impl Fn(f64, f64) -> f64) -> Vec<Vec<(usize, f64)>> {
    (0..m)
        .map(|k| {
            // In source-cell units the destination cell is [k n/m, (k+1) n/m); integer
            // arithmetic finds the cells it touches exactly.
            let first = k * n / m;
            let last = ((k + 1) * n).div_ceil(m);
            (first..last)
                .filter_map(|i| {
                    let lo = (i as f64).max(k as f64 * n as f64 / m as f64) / n as f64;
                    let hi = ((i + 1) as f64).min((k + 1) as f64 * n as f64 / m as f64) / n as f64;
                    (hi > lo).then(|| (i, measure(lo, hi)))
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlaps_partition_each_source_cell() {
        for (n, m) in [(8, 4), (7, 3), (3, 1), (2, 1), (1, 1)] {
            let parts = overlaps(n, m, |a, b| b - a);
            let mut per_source = vec![0.0; n];
            for cell in &parts {
                for &(i, len) in cell {
                    per_source[i] += len;
                }
            }
            assert!(per_source.iter().all(|l| (l - 1.0 / n as f64).abs() < 1e-15), "{n}->{m}: {per_source:?}");
        }
        // Even sizes: exactly two whole cells each.
        assert_eq!(overlaps(8, 4, |a, b| b - a)[1], vec![(2, 0.125), (3, 0.125)]);
    }
}
