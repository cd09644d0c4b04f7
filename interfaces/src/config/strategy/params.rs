//! One robot's strategy parameters: named values, checked, and read from and written to
//! files by name.

use serde::{Deserialize, Serialize};

use super::sections::StrategiesConfig;
use super::{PSO_MOTION_PARAMS, Strategy};
use crate::config::search::{ParamError, SearchParams};

/// One robot's strategy parameters in physical units, in the strategy's order. Written to
/// files as a table of the parameters' names (for the chemotaxis exactly
/// [`SearchParams`]' fields), and read back by matching the names to a strategy's.
#[derive(Debug, Clone, PartialEq)]
pub struct StrategyParams {
    // Invariant: `values.len() == strategy.params().len()`, all finite.
    pub(super) strategy: Strategy,
    pub(super) values: Vec<f64>,
}

impl StrategyParams {
    /// `values` for `strategy`: one per parameter, all finite.
    pub fn new(strategy: Strategy, values: Vec<f64>) -> Result<Self, ParamError> {
        let specs = strategy.params();
        if values.len() != specs.len() {
            return Err(ParamError::Count {
                strategy: strategy.name(),
                expected: specs.len(),
                got: values.len(),
            });
        }
        for (spec, &value) in specs.iter().zip(&values) {
            if !value.is_finite() {
                return Err(ParamError::NotFinite {
                    name: spec.name,
                    value,
                });
            }
        }
        Ok(Self { strategy, values })
    }

    pub fn strategy(&self) -> Strategy {
        self.strategy
    }

    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The value of the parameter called `name`, if the strategy has one.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.index_of(name).map(|i| self.values[i])
    }

    /// Where the parameter called `name` is in the strategy's order, if it has one.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.strategy.params().iter().position(|p| p.name == name)
    }

    /// These values with the `k`-th replaced by `value` (finiteness checked, range not:
    /// that is [`Self::validate`]'s). `k` past the last parameter is a count error.
    pub fn with_value(&self, k: usize, value: f64) -> Result<Self, ParamError> {
        let mut values = self.values.clone();
        match values.get_mut(k) {
            Some(v) => *v = value,
            None => values.push(value),
        }
        Self::new(self.strategy, values)
    }

    /// Check values that arrive from outside (a file, a flag): the strategy can run them.
    /// The chemotaxis: [`SearchParams::validate`]; the random walk: a step size > 0; the
    /// Lévy walk: μ ≥ 1 and `0 < scale_m < settings.levy.max_run_m`; the sweep: a lane
    /// spacing > 0; the PSO-inspired search: every value ≥ 0 and `max_leg_m` above
    /// `settings.pso_motion.min_leg_m`.
    pub fn validate(&self, settings: &StrategiesConfig) -> Result<(), ParamError> {
        let v = &self.values;
        match self.strategy {
            Strategy::Chemotaxis => SearchParams::from_array([v[0], v[1], v[2], v[3]]).validate(),
            Strategy::RandomWalk if v[0] > 0.0 => Ok(()),
            Strategy::RandomWalk => Err(ParamError::NonPositiveStep(v[0])),
            Strategy::Levy => {
                let max = settings.levy.max_run_m;
                if v[0] >= 1.0 && v[1] > 0.0 && v[1] < max {
                    Ok(())
                } else {
                    Err(ParamError::Strategy {
                        strategy: Strategy::Levy.name(),
                        reason: format!(
                            "exponent must be >= 1 and 0 < scale_m < max_run_m ({max}), got \
                             exponent {}, scale_m {}",
                            v[0], v[1]
                        ),
                    })
                }
            }
            Strategy::Sweep if v[0] > 0.0 => Ok(()),
            Strategy::Sweep => Err(ParamError::Strategy {
                strategy: Strategy::Sweep.name(),
                reason: format!("lane_spacing_m must be > 0, got {}", v[0]),
            }),
            Strategy::PsoMotion => check_pso_motion(v, settings.pso_motion.min_leg_m),
        }
    }

    /// The chemotaxis' typed view, if these are its parameters.
    pub fn as_search_params(&self) -> Option<SearchParams> {
        (self.strategy == Strategy::Chemotaxis)
            .then(|| SearchParams::from_array([0, 1, 2, 3].map(|i| self.values[i])))
    }
}

/// The PSO-inspired search's rule for its values (`[inertia, own_weight, neighbour_weight,
/// range_m, max_leg_m]`): each >= 0, and `max_leg_m` above the fixed `min_leg_m`; a NaN
/// fails. One rule for [`StrategyParams::validate`] and the strategy's own constructor.
pub fn check_pso_motion(values: &[f64], min_leg_m: f64) -> Result<(), ParamError> {
    let bad = PSO_MOTION_PARAMS.iter().zip(values).find(|&(spec, &x)| {
        x.is_nan()
            || if spec.name == "max_leg_m" {
                x <= min_leg_m
            } else {
                x < 0.0
            }
    });
    match bad {
        None => Ok(()),
        Some((spec, x)) => Err(ParamError::Strategy {
            strategy: Strategy::PsoMotion.name(),
            reason: if spec.name == "max_leg_m" {
                format!("{} {} ({min_leg_m}), got {x}", spec.name, spec.valid)
            } else {
                format!("{} {}, got {x}", spec.name, spec.valid)
            },
        }),
    }
}

/// `name value` pairs, two decimals: "exponent 2.00, scale_m 0.10".
impl std::fmt::Display for StrategyParams {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (k, (spec, v)) in self.strategy.params().iter().zip(&self.values).enumerate() {
            if k > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{} {v:.2}", spec.name)?;
        }
        Ok(())
    }
}

impl From<SearchParams> for StrategyParams {
    fn from(p: SearchParams) -> Self {
        Self {
            strategy: Strategy::Chemotaxis,
            values: p.to_array().to_vec(),
        }
    }
}

impl Serialize for StrategyParams {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = s.serialize_map(Some(self.values.len()))?;
        for (spec, value) in self.strategy.params().iter().zip(&self.values) {
            map.serialize_entry(spec.name, value)?;
        }
        map.end()
    }
}

impl<'de> Deserialize<'de> for StrategyParams {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let entries: Vec<(String, f64)> = serde_entries(d)?;
        let names: Vec<&str> = entries.iter().map(|(n, _)| n.as_str()).collect();
        // By name, in any order (a JSON value does not keep the order of its keys); each
        // of the strategy's names exactly once.
        let strategy = Strategy::ALL
            .into_iter()
            .find(|s| {
                let specs = s.params();
                specs.len() == names.len()
                    && specs
                        .iter()
                        .all(|p| names.iter().filter(|&&n| n == p.name).count() == 1)
            })
            .ok_or_else(|| {
                let known: Vec<String> = Strategy::ALL
                    .iter()
                    .map(|s| {
                        let names: Vec<&str> = s.params().iter().map(|p| p.name).collect();
                        format!("{}: {}", s.name(), names.join(", "))
                    })
                    .collect();
                D::Error::custom(format!(
                    "parameters ({}) are no strategy's ({})",
                    names.join(", "),
                    known.join("; ")
                ))
            })?;
        let values = strategy
            .params()
            .iter()
            .map(|p| {
                entries
                    .iter()
                    .find(|(n, _)| n == p.name)
                    .map_or(f64::NAN, |&(_, v)| v)
            })
            .collect();
        Self::new(strategy, values).map_err(D::Error::custom)
    }
}

/// A map's entries.
fn serde_entries<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<(String, f64)>, D::Error> {
    struct Entries;
    impl<'de> serde::de::Visitor<'de> for Entries {
        type Value = Vec<(String, f64)>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a table of parameter names and numbers")
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(
            self,
            mut a: A,
        ) -> Result<Self::Value, A::Error> {
            let mut out = Vec::new();
            while let Some(entry) = a.next_entry::<String, f64>()? {
                if out.len() >= MAX_PARAMS {
                    return Err(serde::de::Error::custom(format!(
                        "more than {MAX_PARAMS} parameters"
                    )));
                }
                out.push(entry);
            }
            Ok(out)
        }
    }
    d.deserialize_map(Entries)
}

/// More parameters than any strategy has: a table longer than this is refused before it is
/// stored.
const MAX_PARAMS: usize = 64;
