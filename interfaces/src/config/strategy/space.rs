//! The PSO's view of a strategy: its parameters' ranges, the dimension, and the scaling of
//! a normalised particle to physical values (§4.1) and back.

use super::sections::StrategiesConfig;
use super::{ParamSpec, Strategy, StrategyParams};
use crate::config::search::{ParamError, ParamRanges};

/// The PSO's search space: a strategy's parameters with their ranges. A particle has one
/// normalised component per parameter, mapped linearly onto its range (§4.1).
#[derive(Debug, Clone, PartialEq)]
pub struct SearchSpace {
    strategy: Strategy,
    ranges: Vec<[f64; 2]>,
}

impl SearchSpace {
    /// The space of `strategy` with the ranges of the configuration's sections.
    pub fn new(strategy: Strategy, chemotaxis: &ParamRanges, others: &StrategiesConfig) -> Self {
        let ranges = match strategy {
            Strategy::Chemotaxis => chemotaxis.as_array().to_vec(),
            Strategy::RandomWalk => vec![chemotaxis.step_size_m],
            Strategy::Levy => vec![others.levy.exponent, others.levy.scale_m],
            Strategy::Sweep => vec![others.sweep.lane_spacing_m],
            Strategy::PsoMotion => {
                let p = &others.pso_motion;
                vec![
                    p.inertia,
                    p.own_weight,
                    p.neighbour_weight,
                    p.range_m,
                    p.max_leg_m,
                ]
            }
        };
        Self { strategy, ranges }
    }

    pub fn strategy(&self) -> Strategy {
        self.strategy
    }

    /// The PSO's dimension.
    pub fn len(&self) -> usize {
        self.ranges.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ranges.is_empty()
    }

    pub fn params(&self) -> &'static [ParamSpec] {
        self.strategy.params()
    }

    pub fn names(&self) -> impl Iterator<Item = &'static str> {
        self.params().iter().map(|p| p.name)
    }

    pub fn ranges(&self) -> &[[f64; 2]] {
        &self.ranges
    }

    /// Map a particle position to the strategy's parameters. §4.1: "any negative value is
    /// considered as 0.0 and any value greater than 1.0 is considered as 1.0 and then
    /// scaled". One component per parameter; a NaN or infinite one is an error (the
    /// optimiser diverged, clamping would hide it).
    pub fn scale(&self, normalised: &[f64]) -> Result<StrategyParams, ParamError> {
        if normalised.len() != self.len() {
            return Err(ParamError::Count {
                strategy: self.strategy.name(),
                expected: self.len(),
                got: normalised.len(),
            });
        }
        let values = self
            .params()
            .iter()
            .zip(&self.ranges)
            .zip(normalised)
            .map(|((spec, [min, max]), &value)| {
                if !value.is_finite() {
                    return Err(ParamError::NotFinite {
                        name: spec.name,
                        value,
                    });
                }
                Ok(min + value.clamp(0.0, 1.0) * (max - min))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(StrategyParams {
            strategy: self.strategy,
            values,
        })
    }

    /// Inverse of [`scale`](Self::scale). Values outside a range map outside `[0, 1]` (not
    /// clamped); a degenerate range maps to 0.
    pub fn normalise(&self, params: &StrategyParams) -> Vec<f64> {
        self.ranges
            .iter()
            .zip(&params.values)
            .map(|([min, max], value)| {
                let width = max - min;
                if width > 0.0 {
                    (value - min) / width
                } else {
                    0.0
                }
            })
            .collect()
    }
}
