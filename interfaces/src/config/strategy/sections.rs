//! `[strategies]`: the ranges and fixed settings of the strategies that are not the
//! paper's, one section each.

use serde::{Deserialize, Serialize};
use std::f64::consts::SQRT_2;

use super::Strategy;
use crate::config::search::ParamError;
use crate::paper;

/// `[strategies.levy]`: the Lévy walk's ranges and its fixed cut-off.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LevyConfig {
    /// Range of the power law's exponent μ. Default `[1, 3]`: from straight lines to a
    /// Brownian walk; Viswanathan et al. (Nature 401, 1999) find μ ≈ 2 best for sparse
    /// targets.
    #[serde(deserialize_with = "crate::config::exact::array")]
    pub exponent: [f64; 2],
    /// Range of the shortest run. Default: the paper's `STEP_SIZE` range (§4.1), so the two
    /// strategies' steps start from the same lengths.
    #[serde(deserialize_with = "crate::config::exact::array")]
    pub scale_m: [f64; 2],
    /// The longest run (not tuned): a longer one would only follow a wall. Default: the
    /// diagonal of the paper's 4 m arena.
    pub max_run_m: f64,
}

impl Default for LevyConfig {
    fn default() -> Self {
        Self {
            exponent: [1.0, 3.0],
            scale_m: paper::STEP_SIZE_RANGE_M,
            max_run_m: paper::ARENA_SIDE_M * SQRT_2,
        }
    }
}

impl LevyConfig {
    /// Every law in the ranges can be sampled: μ ≥ 1 and `0 < scale_m < max_run_m`.
    pub fn validate(&self) -> Result<(), ParamError> {
        let range_ok = |[min, max]: [f64; 2]| min.is_finite() && max.is_finite() && min <= max;
        if !(range_ok(self.exponent) && self.exponent[0] >= 1.0) {
            return Err(ParamError::InvalidRange {
                name: "exponent",
                min: self.exponent[0],
                max: self.exponent[1],
            });
        }
        if !(range_ok(self.scale_m) && self.scale_m[0] > 0.0) {
            return Err(ParamError::InvalidRange {
                name: "scale_m",
                min: self.scale_m[0],
                max: self.scale_m[1],
            });
        }
        if !(self.max_run_m.is_finite() && self.max_run_m > self.scale_m[1]) {
            return Err(ParamError::Strategy {
                strategy: Strategy::Levy.name(),
                reason: format!(
                    "max_run_m ({}) must be finite and above the largest scale_m ({})",
                    self.max_run_m, self.scale_m[1]
                ),
            });
        }
        Ok(())
    }
}

/// `[strategies.sweep]`: the sweep's lane spacing range and its fixed margin.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SweepConfig {
    /// Range of the lane spacing. Default `[0.1, 1.0]` m: from one found radius (§4.1:
    /// 0.10 m) to the paper's longest step.
    #[serde(deserialize_with = "crate::config::exact::array")]
    pub lane_spacing_m: [f64; 2],
    /// How far from the walls the lanes turn (not tuned). Default 0.1 m: the e-puck's
    /// radius and a little, so a lane's end is not inside the wall's avoidance.
    pub margin_m: f64,
}

impl Default for SweepConfig {
    fn default() -> Self {
        Self {
            lane_spacing_m: [paper::FOUND_RADIUS_M, paper::STEP_SIZE_RANGE_M[1]],
            margin_m: 0.1,
        }
    }
}

impl SweepConfig {
    /// A positive lane spacing range, a margin that leaves room in an arena of
    /// `width_m` × `height_m`.
    pub fn validate(&self, width_m: f64, height_m: f64) -> Result<(), ParamError> {
        let [min, max] = self.lane_spacing_m;
        if !(min.is_finite() && max.is_finite() && min > 0.0 && min <= max) {
            return Err(ParamError::InvalidRange {
                name: "lane_spacing_m",
                min,
                max,
            });
        }
        let m = self.margin_m;
        if !(m.is_finite() && m >= 0.0 && 2.0 * m < width_m.min(height_m)) {
            return Err(ParamError::Strategy {
                strategy: Strategy::Sweep.name(),
                reason: format!(
                    "margin_m ({m}) must be >= 0 and leave room in the {width_m} × {height_m} m arena"
                ),
            });
        }
        Ok(())
    }
}

/// `[strategies.pso_motion]`: the PSO-inspired search's ranges and its fixed shortest leg.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PsoMotionConfig {
    /// Range of the inertia. Default `[0, 1]`, around the paper's own PSO inertia (§2, 0.6).
    #[serde(deserialize_with = "crate::config::exact::array")]
    pub inertia: [f64; 2],
    /// Range of the attraction to the robot's own best. Default `[0, 2]`: up to the paper's
    /// personal weight (§2).
    #[serde(deserialize_with = "crate::config::exact::array")]
    pub own_weight: [f64; 2],
    /// Range of the attraction to a neighbour's best. Default `[0, 2]`: up to the paper's
    /// neighbourhood weight (§2).
    #[serde(deserialize_with = "crate::config::exact::array")]
    pub neighbour_weight: [f64; 2],
    /// Range of the hearing range. Default: the paper's `RL_RANGE` range (§4.1), the same
    /// board.
    #[serde(deserialize_with = "crate::config::exact::array")]
    pub range_m: [f64; 2],
    /// Range of the longest leg. Default: the paper's `STEP_SIZE` range (§4.1).
    #[serde(deserialize_with = "crate::config::exact::array")]
    pub max_leg_m: [f64; 2],
    /// The shortest leg (not tuned): a particle that has stopped still drives this far, so
    /// that it keeps sensing. Default 0.05 m, half the found radius (§4.1).
    pub min_leg_m: f64,
}

impl Default for PsoMotionConfig {
    fn default() -> Self {
        Self {
            inertia: [0.0, 1.0],
            own_weight: [0.0, paper::PSO_PERSONAL_WEIGHT],
            neighbour_weight: [0.0, paper::PSO_NEIGHBOURHOOD_WEIGHT],
            range_m: paper::RL_RANGE_RANGE_M,
            max_leg_m: paper::STEP_SIZE_RANGE_M,
            min_leg_m: paper::FOUND_RADIUS_M / 2.0,
        }
    }
}

impl PsoMotionConfig {
    /// Finite ranges `min <= max` of values >= 0, and legs longer than the shortest.
    pub fn validate(&self) -> Result<(), ParamError> {
        let ranges = [
            ("inertia", self.inertia),
            ("own_weight", self.own_weight),
            ("neighbour_weight", self.neighbour_weight),
            ("range_m", self.range_m),
            ("max_leg_m", self.max_leg_m),
        ];
        for (name, [min, max]) in ranges {
            if !(min.is_finite() && max.is_finite() && min >= 0.0 && min <= max) {
                return Err(ParamError::InvalidRange { name, min, max });
            }
        }
        let m = self.min_leg_m;
        if !(m.is_finite() && m > 0.0 && m < self.max_leg_m[0]) {
            return Err(ParamError::Strategy {
                strategy: Strategy::PsoMotion.name(),
                reason: format!(
                    "min_leg_m ({m}) must be > 0 and below the shortest max_leg_m ({})",
                    self.max_leg_m[0]
                ),
            });
        }
        Ok(())
    }
}

/// `[strategies]`: the ranges and fixed settings of the strategies that are not the paper's
/// (the chemotaxis' ranges are `[param_ranges]`, §4.1).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StrategiesConfig {
    pub levy: LevyConfig,
    pub sweep: SweepConfig,
    pub pso_motion: PsoMotionConfig,
}
