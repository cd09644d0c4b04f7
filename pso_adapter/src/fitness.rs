//! Individual fitness of one evaluation (§4.1): the robot's perceived emission intensity,
//! averaged over every control-step sample of the evaluation and normalised by the sensor's
//! upper limit (255), so it lies in [0, 1].
//!
//! Both the in-process driver and the ROS 2 adapter node measure fitness with this type.

use serde::{Deserialize, Serialize};

use crate::PsoError;

/// Running mean of intensity samples over one evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FitnessMeter {
    max_intensity: f64,
    sum: f64,
    samples: u64,
    rejected: u64,
}

impl FitnessMeter {
    /// A meter normalising by `max_intensity` (§4.1: 255). A non-finite or non-positive
    /// limit is an error.
    pub fn new(max_intensity: f64) -> Result<Self, PsoError> {
        if !(max_intensity.is_finite() && max_intensity > 0.0) {
            return Err(PsoError::InvalidParameter {
                name: "max_intensity",
                reason: "must be finite and > 0",
            });
        }
        Ok(Self {
            max_intensity,
            sum: 0.0,
            samples: 0,
            rejected: 0,
        })
    }

    /// Add one sample. Non-finite samples are counted as rejected and otherwise ignored;
    /// samples above the limit are clamped to it (the sensor saturates there), negative
    /// ones to 0.
    pub fn record(&mut self, intensity: f64) {
        if intensity.is_finite() {
            self.sum += intensity.clamp(0.0, self.max_intensity);
            self.samples += 1;
        } else {
            self.rejected += 1;
        }
    }

    /// Mean normalised intensity so far, `None` before the first sample.
    pub fn fitness(&self) -> Option<f64> {
        (self.samples > 0).then(|| self.sum / (self.samples as f64 * self.max_intensity))
    }

    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// Samples ignored because they were not finite.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Start a new evaluation.
    pub fn reset(&mut self) {
        self.sum = 0.0;
        self.samples = 0;
        self.rejected = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_normalised_clamped_and_nan_rejected() {
        let mut m = FitnessMeter::new(255.0).unwrap();
        assert_eq!(m.fitness(), None);
        for v in [51.0, 102.0, f64::NAN, 1000.0] {
            m.record(v);
        }
        assert_eq!(m.samples(), 3);
        assert_eq!(m.rejected(), 1);
        let expected = (51.0 + 102.0 + 255.0) / (3.0 * 255.0);
        assert!((m.fitness().unwrap() - expected).abs() < 1e-12);
        m.reset();
        assert_eq!(m.fitness(), None);
        assert!(FitnessMeter::new(0.0).is_err());
        assert!(FitnessMeter::new(f64::NAN).is_err());
    }
}
