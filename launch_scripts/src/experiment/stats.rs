//! Small descriptive statistics used by the per-iteration records.

/// Mean and standard error of the mean (sample standard deviation / √n). An empty slice
/// gives `(NaN, NaN)`; a single value has no spread estimate and gives a standard error
/// of 0.
pub fn mean_and_sem(values: &[f64]) -> (f64, f64) {
    let n = values.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (mean, 0.0);
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    (mean, (var / n as f64).sqrt())
}

/// A mean and its standard error (over runs, evaluations or robots).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MeanSem {
    pub mean: f64,
    pub sem: f64,
}

impl MeanSem {
    /// [`mean_and_sem`] of `values`.
    pub fn of(values: &[f64]) -> Self {
        let (mean, sem) = mean_and_sem(values);
        Self { mean, sem }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_sem_by_hand() {
        // 2, 4, 4, 4, 5, 5, 7, 9: mean 5, sample variance 32/7.
        let (m, s) = mean_and_sem(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert_eq!(m, 5.0);
        assert!((s - (32.0f64 / 7.0 / 8.0).sqrt()).abs() < 1e-12);
        assert_eq!(mean_and_sem(&[3.0]), (3.0, 0.0));
        assert!(mean_and_sem(&[]).0.is_nan());
    }
}
