//! The world's part of the experiment (`[world]`): arena, robots, sensors, emission model.
//! The paper's numbers (§4.1) come from [`crate::paper`], the e-puck's from the Webots model
//! ([`EpuckGeometry`] and the IR table below).

use serde::{Deserialize, Serialize};

use super::{ConfigError, non_negative, positive};
use crate::paper;
use crate::robot::EpuckGeometry;

/// The whole world: arena, robots, sensors, emission model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WorldConfig {
    pub arena: ArenaConfig,
    /// Number of e-pucks (§4.1: 50, one per PSO particle).
    pub robots: usize,
    pub geometry: EpuckGeometry,
    /// Control (and sampling) period: §4.1 samples the intensity every 64 ms.
    pub control_step_s: f64,
    pub emission: EmissionConfig,
    pub proximity: ProximityConfig,
    pub range_and_bearing: RangeAndBearingConfig,
    pub contacts: ContactConfig,
    /// Free gap kept between robots, and between robots and walls, when placing them.
    pub placement_clearance_m: f64,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            arena: ArenaConfig::default(),
            robots: paper::ROBOTS,
            geometry: EpuckGeometry::default(),
            control_step_s: paper::CONTROL_STEP_S,
            emission: EmissionConfig::default(),
            proximity: ProximityConfig::default(),
            range_and_bearing: RangeAndBearingConfig::default(),
            contacts: ContactConfig::default(),
            placement_clearance_m: 0.01,
        }
    }
}

/// The walled, obstacle-free square arena of §4.1 (Fig. 1b). Walls lie on x = 0,
/// x = `width_m`, y = 0, y = `height_m`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArenaConfig {
    pub width_m: f64,
    pub height_m: f64,
}

impl Default for ArenaConfig {
    fn default() -> Self {
        Self {
            width_m: paper::ARENA_SIDE_M,
            height_m: paper::ARENA_SIDE_M,
        }
    }
}

/// The emission model of §4.1: `I_i = |N(0, σ)| + Σ_j P_j / d_ij²`, capped at the sensor's
/// upper limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EmissionConfig {
    /// σ of the Gaussian whose absolute value is the background noise η (§4.1: 10).
    pub noise_sigma: f64,
    /// Upper intensity limit (§4.1: 255); also the normaliser of individual fitness.
    pub max_intensity: f64,
    /// A target is found when a robot comes within this distance of it (§4.1: "within
    /// range r = 0.10 m"), measured per [`Self::found_measured_from`].
    pub found_radius_m: f64,
    /// Where on the robot [`Self::found_radius_m`] is measured from (§4.1 does not say).
    pub found_measured_from: FoundMeasuredFrom,
    /// What the upper limit [`Self::max_intensity`] caps (§4.1 gives the limit, not where
    /// it applies).
    pub cap_applies_to: IntensityCap,
    /// Targets farther than this from a robot add nothing to its intensity. Not the paper's
    /// model (§4.1 sums every target, and so does the default, `None`); an option for
    /// arenas much larger than the paper's, where the sum over every target costs each
    /// robot time in proportion to the number of targets and adds a background that grows
    /// with the arena's size. With the paper arena's diagonal (5.66 m) no robot in a 4 m
    /// arena misses a target. Targets in range are summed in the order of the world's
    /// target grid, so results differ in the last bits from `None` even when every target
    /// is in range.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensing_range_m: Option<f64>,
}

impl Default for EmissionConfig {
    fn default() -> Self {
        Self {
            noise_sigma: paper::NOISE_SIGMA,
            max_intensity: paper::MAX_INTENSITY,
            found_radius_m: paper::FOUND_RADIUS_M,
            found_measured_from: FoundMeasuredFrom::default(),
            cap_applies_to: IntensityCap::default(),
            sensing_range_m: None,
        }
    }
}

impl EmissionConfig {
    /// Centre-to-target distance below which a target is found: the found radius, plus
    /// the body radius when it is measured from the body's edge.
    pub fn found_distance_m(&self, body_radius_m: f64) -> f64 {
        match self.found_measured_from {
            FoundMeasuredFrom::Centre => self.found_radius_m,
            FoundMeasuredFrom::BodyEdge => self.found_radius_m + body_radius_m,
        }
    }
}

/// "If a robot comes within range r = 0.10 m of a target" (§4.1): of the robot's centre or
/// of its body?
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FoundMeasuredFrom {
    /// The robot's centre, where its intensity sensor is modelled (default: the same point
    /// the emission law's `d_ij` is measured from).
    #[default]
    Centre,
    /// The robot's body edge: the centre within `r` + body radius (0.137 m on the e-puck),
    /// as a target touched by a robot's bumper would count.
    BodyEdge,
}

/// Where the sensor limit of §4.1 ("upper limit of 255") applies. A cap on sensing alone
/// is the same as both: individual fitness is computed from the sensed value.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntensityCap {
    /// The sensor saturates (default: a real light or sound sensor does): the controller
    /// and the fitness both see at most `max_intensity`, so near a target the intensity
    /// stops rising and step ends compare equal readings.
    #[default]
    SensingAndFitness,
    /// Only the fitness sample is capped (and normalised) at `max_intensity`; the
    /// controller compares uncapped intensities, so the gradient stays visible up to the
    /// found radius.
    FitnessOnly,
}

/// IR proximity sensors: a ray from each sensor's mount point along its direction, turned
/// into e-puck units by a response table. What the table means, read forwards (the
/// simulated sensors) and backwards (`ps<k>` ranges), is [`crate::proximity`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProximityConfig {
    /// Response table rows `[distance_m, value, relative_noise_std]`, distances increasing.
    /// The last row's distance is the useful range; beyond it the sensor reads the last
    /// value, without noise. Default: the Webots e-puck `lookupTable`.
    #[serde(deserialize_with = "super::exact::rows")]
    pub response: Vec<[f64; 3]>,
}

impl Default for ProximityConfig {
    fn default() -> Self {
        Self {
            response: vec![
                [0.0, 4095.0, 0.002],
                [0.005, 2133.33, 0.003],
                [0.01, 1465.73, 0.007],
                [0.015, 601.46, 0.0406],
                [0.02, 383.84, 0.01472],
                [0.03, 234.93, 0.0241],
                [0.04, 158.03, 0.0287],
                [0.05, 120.0, 0.04225],
                [0.06, 104.09, 0.03065],
                [0.07, 67.19, 0.0242],
            ],
        }
    }
}

/// The relative-localisation and communication board (§3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RangeAndBearingConfig {
    /// Hardware range; a controller applies its own, shorter `RL_RANGE` on top (§4.1 scales
    /// RL_RANGE to at most 3.9 m).
    pub range_m: f64,
}

impl Default for RangeAndBearingConfig {
    fn default() -> Self {
        Self {
            range_m: paper::RL_RANGE_RANGE_M[1],
        }
    }
}

/// Contact resolution between robots and with the walls.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ContactConfig {
    /// Projection sweeps per control step at most.
    pub max_iterations: usize,
    /// Stop sweeping once no pair interpenetrates by more than this.
    pub tolerance_m: f64,
}

impl Default for ContactConfig {
    fn default() -> Self {
        Self {
            max_iterations: 64,
            tolerance_m: 1e-4,
        }
    }
}

impl WorldConfig {
    /// Reject configurations the world cannot run.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let max = super::limits::MAX_ROBOTS;
        if !(1..=max).contains(&self.robots) {
            return Err(ConfigError::invalid(
                "world.robots",
                format!("must be between 1 and {max}, got {}", self.robots),
            ));
        }
        positive("world.arena.width_m", self.arena.width_m)?;
        positive("world.arena.height_m", self.arena.height_m)?;
        positive("world.control_step_s", self.control_step_s)?;
        let g = &self.geometry;
        positive("world.geometry.body_radius_m", g.body_radius_m)?;
        positive("world.geometry.wheel_radius_m", g.wheel_radius_m)?;
        positive("world.geometry.axle_length_m", g.axle_length_m)?;
        positive(
            "world.geometry.max_wheel_speed_rad_s",
            g.max_wheel_speed_rad_s,
        )?;
        non_negative(
            "world.geometry.proximity_mount_radius_m",
            g.proximity_mount_radius_m,
        )?;
        if g.proximity_angles_rad.iter().any(|a| !a.is_finite()) {
            return Err(ConfigError::invalid(
                "world.geometry.proximity_angles_rad",
                "must be finite",
            ));
        }
        if 2.0 * g.body_radius_m >= self.arena.width_m.min(self.arena.height_m) {
            return Err(ConfigError::invalid(
                "world.arena",
                "is smaller than one robot",
            ));
        }
        non_negative("world.emission.noise_sigma", self.emission.noise_sigma)?;
        positive("world.emission.max_intensity", self.emission.max_intensity)?;
        non_negative(
            "world.emission.found_radius_m",
            self.emission.found_radius_m,
        )?;
        if let Some(range) = self.emission.sensing_range_m {
            positive("world.emission.sensing_range_m", range)?;
        }
        non_negative(
            "world.range_and_bearing.range_m",
            self.range_and_bearing.range_m,
        )?;
        non_negative("world.contacts.tolerance_m", self.contacts.tolerance_m)?;
        non_negative("world.placement_clearance_m", self.placement_clearance_m)?;
        let table = &self.proximity.response;
        if table.is_empty() {
            return Err(ConfigError::invalid(
                "world.proximity.response",
                "needs at least one row",
            ));
        }
        if table.iter().flatten().any(|v| !v.is_finite()) {
            return Err(ConfigError::invalid(
                "world.proximity.response",
                "must be finite",
            ));
        }
        if table.windows(2).any(|w| w[1][0] <= w[0][0]) || table[0][0] < 0.0 {
            return Err(ConfigError::invalid(
                "world.proximity.response",
                "distances must start >= 0 and increase",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_validates_and_bad_values_are_named() {
        WorldConfig::default().validate().unwrap();
        let mut c = WorldConfig::default();
        c.arena.width_m = f64::NAN;
        let err = c.validate().unwrap_err().to_string();
        assert!(err.contains("arena.width_m"), "{err}");
        let mut c = WorldConfig::default();
        c.proximity.response = vec![[0.02, 1.0, 0.0], [0.01, 0.5, 0.0]];
        assert!(c.validate().is_err());
    }
}
