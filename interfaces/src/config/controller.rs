//! The controller's fixed (non-evolved) settings (`[controller]`): speeds, control period,
//! obstacle threshold, sensor layout.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use super::{ConfigError, ControllerChoices, positive};
use crate::paper;
use crate::robot::{EpuckGeometry, PROXIMITY_SENSORS};

/// Controller settings that the paper does not adapt. Every field has a default derived from
/// [`EpuckGeometry::default`] and the paper's 64 ms sampling period (§4.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerConfig {
    /// Speed while stepping forward. Default: the e-puck's top speed (≈ 0.1256 m/s), so a step
    /// takes as little of the 120 s evaluation as possible.
    pub forward_speed_m_s: f64,
    /// Turn-rate limit when turning in place (to a new bearing or away from an obstacle).
    /// Default: the e-puck's top turn rate (≈ 4.83 rad/s).
    pub turn_speed_rad_s: f64,
    /// Control period the controller is stepped at (§4.1: sampling every 64 ms). Used to
    /// size the last turn command so that a turn lands on the bearing without overshoot.
    pub control_step_s: f64,
    /// A turn is finished once `|bearing − heading|` is at most this.
    pub heading_tolerance_rad: f64,
    /// A front/side proximity reading strictly above this is an obstacle. Default 150, about
    /// 4 cm on the e-puck's IR response curve.
    pub obstacle_threshold: f64,
    /// What an intensity *equal* to the previous step's means. §3 keeps the bearing if the
    /// intensity is "higher" and chooses a new one if it is "lower"; equality is neither.
    /// `true` (default) follows the turn condition literally: only a lower reading makes
    /// the robot turn. With noisy readings equality practically happens only at the
    /// sensor's cap (255), within about 0.2 m of a P = 10 target, where `false` would turn
    /// a robot away from the target it is about to reach. The choice changes the results
    /// markedly; README "Reproduction: what we checked" has both.
    pub keep_bearing_on_equal: bool,
    /// Mounting angles of `ps0`..`ps7` (CCW positive). Sensors with `|angle| <= 90°` are the
    /// front/side sensors watched while driving; negative angles are the right side.
    #[serde(deserialize_with = "super::exact::array")]
    pub proximity_angles_rad: [f64; PROXIMITY_SENSORS],
    /// The controller's open modelling choices. Not part of `[controller]`: they are set
    /// from the experiment's `[model.controller]` ([`super::ExperimentConfig::controller_config`]),
    /// their one place in a file.
    #[serde(skip)]
    pub choices: ControllerChoices,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self::from_geometry(&EpuckGeometry::default())
    }
}

impl ControllerConfig {
    /// Defaults for a given robot: its top speeds and its sensor layout.
    pub fn from_geometry(geometry: &EpuckGeometry) -> Self {
        Self {
            forward_speed_m_s: geometry.max_linear_speed_m_s(),
            turn_speed_rad_s: geometry.max_angular_speed_rad_s(),
            control_step_s: paper::CONTROL_STEP_S,
            heading_tolerance_rad: 0.02,
            obstacle_threshold: 150.0,
            keep_bearing_on_equal: true,
            proximity_angles_rad: geometry.proximity_angles_rad,
            choices: ControllerChoices::default(),
        }
    }

    /// Check values that arrive from outside (file, ROS parameters).
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("controller.forward_speed_m_s", self.forward_speed_m_s)?;
        positive("controller.turn_speed_rad_s", self.turn_speed_rad_s)?;
        positive("controller.control_step_s", self.control_step_s)?;
        let tol = self.heading_tolerance_rad;
        if !(tol.is_finite() && (0.0..PI).contains(&tol)) {
            return Err(ConfigError::invalid(
                "controller.heading_tolerance_rad",
                format!("must be finite and in [0, π), got {tol}"),
            ));
        }
        if !self.obstacle_threshold.is_finite() {
            return Err(ConfigError::invalid(
                "controller.obstacle_threshold",
                format!("must be finite, got {}", self.obstacle_threshold),
            ));
        }
        if let Some(value) = self.proximity_angles_rad.iter().find(|a| !a.is_finite()) {
            return Err(ConfigError::invalid(
                "controller.proximity_angles_rad",
                format!("must be finite, got {value}"),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_follow_geometry() {
        let c = ControllerConfig::default();
        c.validate().unwrap();
        assert!((c.forward_speed_m_s - 0.1256).abs() < 1e-9);
        assert!((c.turn_speed_rad_s - 2.0 * 0.1256 / 0.052).abs() < 1e-9);
        assert_eq!(c.control_step_s, paper::CONTROL_STEP_S);
        assert_eq!(
            c.proximity_angles_rad,
            EpuckGeometry::default().proximity_angles_rad
        );
    }

    #[test]
    fn validate_rejects_bad_values() {
        let bad = [
            ControllerConfig {
                forward_speed_m_s: 0.0,
                ..Default::default()
            },
            ControllerConfig {
                turn_speed_rad_s: f64::NAN,
                ..Default::default()
            },
            ControllerConfig {
                control_step_s: -0.1,
                ..Default::default()
            },
            ControllerConfig {
                heading_tolerance_rad: -0.1,
                ..Default::default()
            },
            ControllerConfig {
                obstacle_threshold: f64::INFINITY,
                ..Default::default()
            },
        ];
        for c in bad {
            assert!(c.validate().is_err(), "{c:?}");
        }
    }

    #[test]
    fn serde_defaults_and_rejects_unknown() {
        let c: ControllerConfig = serde_json::from_str(r#"{"obstacle_threshold": 300.0}"#).unwrap();
        assert_eq!(c.obstacle_threshold, 300.0);
        assert_eq!(c.control_step_s, paper::CONTROL_STEP_S);
        assert!(serde_json::from_str::<ControllerConfig>(r#"{"speed": 1.0}"#).is_err());
    }
}
