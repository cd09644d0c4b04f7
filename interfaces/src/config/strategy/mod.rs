//! Which search strategy the robots run (`model.controller.strategy`), its free parameters
//! (what the PSO tunes) and their ranges.
//!
//! Each strategy declares its parameters ([`ParamSpec`]: name, unit, what it means); the
//! configuration holds their ranges: §3's chemotaxis (and the random walk's step size) in
//! `[param_ranges]` (§4.1), every other strategy in its own `[strategies.<name>]` section,
//! beside its fixed settings. [`SearchSpace`] is the one view the PSO and the studies take
//! of it: names and ranges in the strategy's order, the PSO's dimension, the scaling of a
//! normalised particle to physical values (§4.1) and back.

mod params;
mod sections;
mod space;

pub use params::{StrategyParams, check_pso_motion};
pub use sections::{LevyConfig, PsoMotionConfig, StrategiesConfig, SweepConfig};
pub use space::SearchSpace;

use serde::{Deserialize, Serialize};

use super::search::PARAM_NAMES;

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

pub(super) const PSO_MOTION_PARAMS: [ParamSpec; 5] = [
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::search::ParamRanges;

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
