//! Which search strategy the robots run (`model.controller.strategy`), its free parameters
//! (what the PSO tunes) and their ranges.
//!
//! Each strategy declares its parameters ([`ParamSpec`]: name, unit, what it means); the
//! configuration holds their ranges: §3's chemotaxis (and the random walk's step size) in
//! `[param_ranges]` (§4.1), every other strategy in its own `[strategies.<name>]` section,
//! beside its fixed settings. [`SearchSpace`] is the one view the PSO and the studies take
//! of it: names and ranges in the strategy's order, the PSO's dimension, the scaling of a
//! normalised particle to physical values (§4.1) and back.

use serde::{Deserialize, Serialize};
use std::f64::consts::SQRT_2;

use super::search::{PARAM_NAMES, ParamError, ParamRanges, SearchParams};
use crate::paper;

/// One free parameter of a strategy, as the PSO, the studies and the reports name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParamSpec {
    /// The key in configuration ranges, parameter files and CSV columns (units in the name).
    pub name: &'static str,
    /// The unit, for axis labels ("m", "rad", "" for a pure number).
    pub unit: &'static str,
    /// What it does, in a line.
    pub about: &'static str,
    /// What [`StrategyParams::validate`] accepts, in words (a ROS parameter's
    /// `additional_constraints` on the search node).
    pub valid: &'static str,
}

const CHEMOTAXIS_PARAMS: [ParamSpec; 4] = [
    ParamSpec {
        name: PARAM_NAMES[0],
        unit: "m",
        about: "STEP_SIZE: distance driven between two intensity measurements (§3)",
        valid: "must be > 0",
    },
    ParamSpec {
        name: PARAM_NAMES[1],
        unit: "m",
        about: "RL_RANGE: neighbours within this range are perceived when choosing a bearing (§3)",
        valid: "must be >= 0",
    },
    ParamSpec {
        name: PARAM_NAMES[2],
        unit: "rad",
        about: "CW_LIMIT: largest clockwise offset from 180° of a random bearing (§3)",
        valid: "must be >= 0",
    },
    ParamSpec {
        name: PARAM_NAMES[3],
        unit: "rad",
        about: "CCW_LIMIT: largest counter-clockwise offset from 180° of a random bearing (§3)",
        valid: "must be >= 0",
    },
];

const RANDOM_WALK_PARAMS: [ParamSpec; 1] = [ParamSpec {
    name: PARAM_NAMES[0],
    unit: "m",
    about: "distance driven between two uniformly random new bearings",
    valid: "must be > 0",
}];

const LEVY_PARAMS: [ParamSpec; 2] = [
    ParamSpec {
        name: "exponent",
        unit: "",
        about: "μ of the run lengths' power law p(ℓ) ∝ ℓ^−μ (1: straight lines, 3: Brownian)",
        valid: "must be >= 1",
    },
    ParamSpec {
        name: "scale_m",
        unit: "m",
        about: "the shortest run ℓ_min, where the power law starts",
        valid: "must be > 0 and < strategies.levy.max_run_m",
    },
];

const SWEEP_PARAMS: [ParamSpec; 1] = [ParamSpec {
    name: "lane_spacing_m",
    unit: "m",
    about: "distance between two lanes of a robot's boustrophedon sweep",
    valid: "must be > 0",
}];

const PSO_MOTION_PARAMS: [ParamSpec; 5] = [
    ParamSpec {
        name: "inertia",
        unit: "",
        about: "w: how much of the last leg carries into the next (the §2 update's inertia)",
        valid: "must be >= 0",
    },
    ParamSpec {
        name: "own_weight",
        unit: "",
        about: "attraction to the best place the robot itself sensed in this evaluation",
        valid: "must be >= 0",
    },
    ParamSpec {
        name: "neighbour_weight",
        unit: "",
        about: "attraction to the best place a neighbour within range_m reported",
        valid: "must be >= 0",
    },
    ParamSpec {
        name: "range_m",
        unit: "m",
        about: "neighbours within this range are heard (the board's own range caps it)",
        valid: "must be >= 0",
    },
    ParamSpec {
        name: "max_leg_m",
        unit: "m",
        about: "the longest leg (a particle's velocity clamp)",
        valid: "must be > strategies.pso_motion.min_leg_m",
    },
];

/// The search a robot runs: what it does at each step end. Every strategy drives the same
/// straight steps, turns and avoids obstacles the same way (the mover), and shares the same
/// intensity with its neighbours.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Strategy {
    /// §3: keep the bearing while the intensity rises, else head for a brighter neighbour
    /// within `RL_RANGE` or a random bearing in the arc behind (default).
    #[default]
    Chemotaxis,
    /// A baseline, not the paper's controller: after every step a uniformly random bearing
    /// over the full circle, whatever the intensity and the neighbours. Its one parameter is
    /// the step size, in `param_ranges.step_size_m`'s range. Obstacle avoidance as configured.
    RandomWalk,
    /// The classic foraging baseline: straight runs with lengths from a truncated power
    /// law (`[strategies.levy]`), each in a uniformly random direction.
    Levy,
    /// "Standard 'optimal' search" (§6): the arena split into one strip per robot, each
    /// swept boustrophedon, `lane_spacing_m` apart (`[strategies.sweep]`). Needs a global
    /// frame: the robot's odometry is taken to be the arena's (exact in simulation; on a
    /// real robot it drifts).
    Sweep,
    /// PSO-inspired physical search (the line of work §6 asks to compare with): each robot
    /// moves like a particle, its legs from inertia and attractions to the best place it
    /// sensed and the best place a neighbour reported (`[strategies.pso_motion]`). Needs
    /// positions: odometry, exact in simulation (on a real robot it drifts).
    PsoMotion,
}

impl Strategy {
    /// Every strategy, in the order tables and figures list them.
    pub const ALL: [Strategy; 5] = [
        Self::Chemotaxis,
        Self::RandomWalk,
        Self::Levy,
        Self::Sweep,
        Self::PsoMotion,
    ];

    /// The name the configuration uses (serde's, checked by a test).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Chemotaxis => "chemotaxis",
            Self::RandomWalk => "random_walk",
            Self::Levy => "levy",
            Self::Sweep => "sweep",
            Self::PsoMotion => "pso_motion",
        }
    }

    /// Its free parameters, in the order of a particle's components.
    pub fn params(self) -> &'static [ParamSpec] {
        match self {
            Self::Chemotaxis => &CHEMOTAXIS_PARAMS,
            Self::RandomWalk => &RANDOM_WALK_PARAMS,
            Self::Levy => &LEVY_PARAMS,
            Self::Sweep => &SWEEP_PARAMS,
            Self::PsoMotion => &PSO_MOTION_PARAMS,
        }
    }

    /// Whether it needs to know where it is in the arena (a global frame), beyond
    /// relative localisation: the sweep (its strip's place), and the PSO-inspired search
    /// (places remembered by odometry and neighbours' places taken to be in its own frame,
    /// true only when every robot's odometry is exact and starts in the arena's frame, as
    /// in simulation). Comparisons of strategies that assume local sensing only must say
    /// when they include them.
    pub fn needs_global_frame(self) -> bool {
        matches!(self, Self::Sweep | Self::PsoMotion)
    }
}

/// `[strategies.levy]`: the Lévy walk's ranges and its fixed cut-off.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LevyConfig {
    /// Range of the power law's exponent μ. Default `[1, 3]`: from straight lines to a
    /// Brownian walk; Viswanathan et al. (Nature 401, 1999) find μ ≈ 2 best for sparse
    /// targets.
    #[serde(deserialize_with = "super::exact::array")]
    pub exponent: [f64; 2],
    /// Range of the shortest run. Default: the paper's `STEP_SIZE` range (§4.1), so the two
    /// strategies' steps start from the same lengths.
    #[serde(deserialize_with = "super::exact::array")]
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
    #[serde(deserialize_with = "super::exact::array")]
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
    #[serde(deserialize_with = "super::exact::array")]
    pub inertia: [f64; 2],
    /// Range of the attraction to the robot's own best. Default `[0, 2]`: up to the paper's
    /// personal weight (§2).
    #[serde(deserialize_with = "super::exact::array")]
    pub own_weight: [f64; 2],
    /// Range of the attraction to a neighbour's best. Default `[0, 2]`: up to the paper's
    /// neighbourhood weight (§2).
    #[serde(deserialize_with = "super::exact::array")]
    pub neighbour_weight: [f64; 2],
    /// Range of the hearing range. Default: the paper's `RL_RANGE` range (§4.1), the same
    /// board.
    #[serde(deserialize_with = "super::exact::array")]
    pub range_m: [f64; 2],
    /// Range of the longest leg. Default: the paper's `STEP_SIZE` range (§4.1).
    #[serde(deserialize_with = "super::exact::array")]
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

/// One robot's strategy parameters in physical units, in the strategy's order. Written to
/// files as a table of the parameters' names (for the chemotaxis exactly
/// [`SearchParams`]' fields), and read back by matching the names to a strategy's.
#[derive(Debug, Clone, PartialEq)]
pub struct StrategyParams {
    // Invariant: `values.len() == strategy.params().len()`, all finite.
    strategy: Strategy,
    values: Vec<f64>,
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
            Strategy::PsoMotion => {
                let min_leg_m = settings.pso_motion.min_leg_m;
                match PSO_MOTION_PARAMS.iter().zip(v).find(|&(spec, &x)| {
                    if spec.name == "max_leg_m" {
                        x <= min_leg_m
                    } else {
                        x < 0.0
                    }
                }) {
                    None => Ok(()),
                    Some((spec, x)) => Err(ParamError::Strategy {
                        strategy: Strategy::PsoMotion.name(),
                        reason: format!("{} {}, got {x}", spec.name, spec.valid),
                    }),
                }
            }
        }
    }

    /// The chemotaxis' typed view, if these are its parameters.
    pub fn as_search_params(&self) -> Option<SearchParams> {
        (self.strategy == Strategy::Chemotaxis)
            .then(|| SearchParams::from_array([0, 1, 2, 3].map(|i| self.values[i])))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_the_configurations() {
        for s in Strategy::ALL {
            assert_eq!(
                serde_json::to_string(&s).unwrap(),
                format!("\"{}\"", s.name())
            );
        }
    }

    #[test]
    fn the_chemotaxis_space_is_the_papers() {
        let space = SearchSpace::new(
            Strategy::Chemotaxis,
            &ParamRanges::default(),
            &StrategiesConfig::default(),
        );
        assert_eq!(space.len(), 4);
        let p = space.scale(&[0.5; 4]).unwrap();
        let typed = ParamRanges::default().scale(&[0.5; 4]).unwrap();
        assert_eq!(p.as_search_params(), Some(typed));
        assert_eq!(
            serde_json::to_string(&p).unwrap(),
            serde_json::to_string(&typed).unwrap(),
            "the same file format as SearchParams"
        );
        let back: StrategyParams =
            serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
        assert_eq!(back, p);
        for x in space.normalise(&p) {
            assert!((x - 0.5).abs() < 1e-12, "{x}");
        }
    }

    #[test]
    fn spaces_take_their_dimension_from_the_strategy() {
        let others = StrategiesConfig::default();
        let walk = SearchSpace::new(Strategy::RandomWalk, &ParamRanges::default(), &others);
        assert_eq!(walk.names().collect::<Vec<_>>(), ["step_size_m"]);
        let levy = SearchSpace::new(Strategy::Levy, &ParamRanges::default(), &others);
        assert_eq!(levy.names().collect::<Vec<_>>(), ["exponent", "scale_m"]);
        let p = levy.scale(&[0.5, -1.0]).unwrap();
        assert_eq!(p.values(), &[2.0, 0.1]);
        assert_eq!(p.get("exponent"), Some(2.0));
        assert_eq!(p.get("step_size_m"), None);
        let e = levy.scale(&[0.5; 4]).unwrap_err().to_string();
        assert_eq!(e, "strategy levy has 2 parameters, got 4");
        let e = levy.scale(&[f64::NAN, 0.5]).unwrap_err().to_string();
        assert!(e.contains("exponent"), "{e}");
    }

    #[test]
    fn files_name_the_parameters_and_wrong_names_are_errors() {
        let p: StrategyParams =
            serde_json::from_str(r#"{"exponent": 1.5, "scale_m": 0.2}"#).unwrap();
        assert_eq!(p.strategy(), Strategy::Levy);
        let e = serde_json::from_str::<StrategyParams>(r#"{"exponent": 1.5, "scale": 0.2}"#)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("exponent, scale") && e.contains("levy: exponent, scale_m"),
            "{e}"
        );
        // Any order (a JSON value sorts its keys), each name once.
        let p: StrategyParams =
            serde_json::from_str(r#"{"scale_m": 0.2, "exponent": 1.5}"#).unwrap();
        assert_eq!(p.values(), &[1.5, 0.2]);
        let e = serde_json::from_str::<StrategyParams>(r#"{"exponent": 1.5, "exponent": 0.2}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no strategy's"), "{e}");
        let e = serde_json::from_str::<StrategyParams>(r#"{"step_size_m": "x"}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("invalid type"), "{e}");
    }

    #[test]
    fn bad_levy_sections_are_errors_naming_the_key() {
        let ok = LevyConfig::default();
        ok.validate().unwrap();
        let e = LevyConfig {
            exponent: [0.5, 3.0],
            ..ok
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("exponent"), "{e}");
        let e = LevyConfig {
            max_run_m: 0.5,
            ..ok
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("max_run_m (0.5)"), "{e}");
        let e = toml::from_str::<StrategiesConfig>("[levy]\nexponant = [1.0, 2.0]\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("exponant"), "{e}");
    }
}
