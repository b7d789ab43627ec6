//! Order statistics of measured samples, one definition per name: every median and quantile
//! natmo reports is one of these, so that two reports of the same samples agree.

/// The median with the two middle values averaged (`None` for no samples). NaNs sort last.
pub fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// The upper median `v[n/2]` of the sorted samples: always one of the samples (NaN for none).
pub fn upper_median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The `p`-quantile of sorted samples by linear interpolation between the closest ranks
/// (Hyndman and Fan's type 7, the default of R and NumPy); NaN for none.
pub fn quantile_linear(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let x = p * (sorted.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x.fract());
    if i + 1 < sorted.len() {
        sorted[i] * (1.0 - f) + sorted[i + 1] * f
    } else {
        sorted[i]
    }
}

/// The `p`-quantile of sorted samples as the sample at the rounded rank `p·(n − 1)`
/// (`p` clamped to `[0, 1]`); NaN for none. Latency percentiles use it.
pub fn quantile_nearest(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * p.clamp(0.0, 1.0)).round() as usize]
}

/// The `p`-quantile of sorted samples as the smallest sample with at least a fraction `p` of
/// the samples at or below it (the nearest-rank definition, `⌈p·n⌉`); NaN for none.
pub fn quantile_rank(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[k - 1]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_definitions_on_small_samples() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(median(vec![]), None);
        assert_eq!(upper_median(vec![4.0, 1.0, 2.0, 3.0]), 3.0);
        assert!(upper_median(vec![]).is_nan());
        let s = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile_linear(&s, 0.25), 2.0);
        assert_eq!(quantile_linear(&s, 0.1), 1.4);
        assert_eq!(quantile_nearest(&s, 0.9), 5.0);
        assert_eq!(quantile_nearest(&s, 0.5), 3.0);
        assert_eq!(quantile_rank(&s, 0.9), 5.0);
        assert_eq!(quantile_rank(&s, 0.2), 1.0);
        assert_eq!(quantile_rank(&s, 0.21), 2.0);
    }
}
