//! Summary statistics shared by the programs' tables and documents.

/// Arithmetic mean (`NaN` for an empty slice).
pub fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Median (`NaN` for an empty slice).
pub fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// Sample variance (divisor n − 1; `NaN` below two values).
pub fn variance(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return f64::NAN;
    }
    let m = mean(v);
    v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64
}

/// Sample standard deviation (`NaN` below two values).
pub fn std_dev(v: &[f64]) -> f64 {
    variance(v).sqrt()
}

/// Mean, sample standard deviation and coefficient of variation of a sample,
/// each `None` where it is undefined (empty sample; a single value has no
/// deviation) or not finite.
#[derive(
    Debug,
    Clone,
    Copy,
    Default,
    PartialEq,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
pub struct Spread {
    /// Mean.
    pub mean: Option<f64>,
    /// Sample standard deviation (n − 1).
    pub std: Option<f64>,
    /// std / mean.
    pub cv: Option<f64>,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl Spread {
    /// The spread of `v`.
    pub fn of(v: &[f64]) -> Self {
        let std = std_dev(v);
        Self {
            mean: finite(mean(v)),
            std: finite(std),
            cv: finite(std / mean(v)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(mean(&v), 2.5);
        assert_eq!(median(&v), 2.5);
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert!((variance(&v) - 5.0 / 3.0).abs() < 1e-12);
        assert!(variance(&[1.0]).is_nan());
        let s = Spread::of(&v);
        assert_eq!(s.mean, Some(2.5));
        assert!((s.cv.unwrap() - (5.0f64 / 3.0).sqrt() / 2.5).abs() < 1e-15);
        assert_eq!(Spread::of(&[3.0]).std, None);
        assert_eq!(Spread::of(&[]).mean, None);
    }
}
