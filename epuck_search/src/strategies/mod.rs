//! The search strategies, each one implementation of [`SearchStrategy`](crate::SearchStrategy).

mod chemotaxis;
pub mod levy;
pub mod pso_motion;
mod random_walk;
pub mod sweep;

pub use chemotaxis::Chemotaxis;
pub use levy::LevyWalk;
pub use pso_motion::PsoMotionSearch;
pub use random_walk::RandomWalk;
pub use sweep::Sweep;

use epuck_interfaces::config::{
    ControllerConfig, SearchParams, StrategiesConfig, Strategy, StrategyParams,
};

use crate::strategy::RobotContext;
use crate::{ParamError, SearchStrategy};

/// The registry: the implementation of every [`Strategy`] the configuration can name,
/// built with `params` (which say which strategy they are for), the controller's settings,
/// the strategies' fixed settings (`[strategies]`) and the robot it runs on. A new strategy adds a variant to
/// [`Strategy`] (its name and [`ParamSpec`](epuck_interfaces::config::ParamSpec)s, in
/// `epuck_interfaces::config::strategy`), its ranges to the configuration, and an arm here.
pub fn build(
    params: &StrategyParams,
    controller: &ControllerConfig,
    settings: &StrategiesConfig,
    robot: &RobotContext,
) -> Result<Box<dyn SearchStrategy>, ParamError> {
    let v = params.values();
    Ok(match params.strategy() {
        Strategy::Chemotaxis => Box::new(Chemotaxis::new(
            SearchParams::from_array([v[0], v[1], v[2], v[3]]),
            controller.keep_bearing_on_equal,
            controller.choices.neighbour_comparison,
        )),
        Strategy::RandomWalk => Box::new(RandomWalk::new(v[0])),
        Strategy::Levy => Box::new(LevyWalk::new([v[0], v[1]], settings.levy.max_run_m)?),
        Strategy::Sweep => Box::new(Sweep::new(v[0], *robot, settings.sweep.margin_m)?),
        Strategy::PsoMotion => Box::new(PsoMotionSearch::new(
            [v[0], v[1], v[2], v[3], v[4]],
            settings.pso_motion.min_leg_m,
        )?),
    })
}
