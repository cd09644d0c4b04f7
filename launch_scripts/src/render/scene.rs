//! What one frame of an animation shows, independent of where it came from (an in-process
//! replay or a bag) and of how it is drawn: the arena and emission model ([`Stage`]), the
//! targets and the places where targets were just found, every robot's pose, what its
//! controller is doing and its recent trail. [`SceneBuilder`] accumulates these from the
//! control steps a source hands it; it is pure (no I/O, no clock).

use std::collections::VecDeque;

use epuck_interfaces::config::ExperimentConfig;
use epuck_interfaces::robot::{Activity, Pose2};

/// How long the mark of a found target stays, in sim seconds: long enough to catch the eye
/// at a few frames per sim second, short enough not to clutter.
pub const FOUND_MARK_S: f64 = 2.0;

/// A target closer than this to where it was is taken as not moved (a target that jumps has
/// been found: the simulator moves a found target to a random new place, §4.1).
const TARGET_MOVED_M: f64 = 1e-9;

/// What does not change during an evaluation: the arena and the emission model, taken from
/// the experiment's configuration (never from literals, so a changed arena or found radius
/// is drawn as it is simulated).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stage {
    pub arena_width_m: f64,
    pub arena_height_m: f64,
    pub body_radius_m: f64,
    /// Centre-to-target distance within which a target is found (the found radius, from the
    /// centre or the body's edge as configured).
    pub found_distance_m: f64,
    /// σ of the background noise |N(0, σ)| (§4.1).
    pub noise_sigma: f64,
    /// The sensor's upper limit (§4.1: 255).
    pub max_intensity: f64,
    /// Duration of one control step, s.
    pub control_step_s: f64,
}

impl Stage {
    pub fn of(config: &ExperimentConfig) -> Self {
        let w = &config.world;
        Self {
            arena_width_m: w.arena.width_m,
            arena_height_m: w.arena.height_m,
            body_radius_m: w.geometry.body_radius_m,
            found_distance_m: w.emission.found_distance_m(w.geometry.body_radius_m),
            noise_sigma: w.emission.noise_sigma,
            max_intensity: w.emission.max_intensity,
            control_step_s: w.control_step_s,
        }
    }

    /// The mean intensity a robot perceives at `(x_m, y_m)`: the mean of the noise
    /// (σ·√(2/π) for |N(0, σ)|) plus Σ P/d², capped at the sensor's limit. What the heat
    /// map shows: the field the robots climb, without the noise of any one reading.
    pub fn mean_intensity(&self, targets: &[TargetMark], x_m: f64, y_m: f64) -> f64 {
        let noise_mean = self.noise_sigma * (2.0 / std::f64::consts::PI).sqrt();
        let signal: f64 = targets
            .iter()
            .map(|t| {
                let d2 = (x_m - t.x_m).powi(2) + (y_m - t.y_m).powi(2);
                t.power / d2.max(f64::MIN_POSITIVE)
            })
            .sum();
        (noise_mean + signal).min(self.max_intensity)
    }
}

/// A target: where it is and its power P.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetMark {
    pub x_m: f64,
    pub y_m: f64,
    pub power: f64,
}

/// Where a target was found, and how long ago (sim seconds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoundMark {
    pub x_m: f64,
    pub y_m: f64,
    pub age_s: f64,
}

/// One robot in a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotMark {
    pub pose: Pose2,
    /// What its controller is doing; `None` when the source does not say (a bag without
    /// `search_activity`).
    pub activity: Option<Activity>,
    /// Its positions over the last trail length, oldest first, ending at `pose`.
    pub trail: Vec<(f64, f64)>,
}

/// Where the frame stands in the run, for its caption.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Caption {
    /// PSO iteration and evaluation in it (0 or 1), when known.
    pub iteration: Option<u64>,
    pub evaluation: Option<u32>,
    /// What the evaluation is for ("personal bests", "new positions"), when known.
    pub purpose: Option<String>,
    /// Sim seconds since the evaluation began, and its length when known.
    pub time_s: f64,
    pub evaluation_s: Option<f64>,
    /// Targets found so far in the evaluation.
    pub targets_found: u64,
}

/// Everything one frame shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub stage: Stage,
    pub caption: Caption,
    pub targets: Vec<TargetMark>,
    pub found: Vec<FoundMark>,
    /// Robots by index; `None` for one not seen yet (a bag that starts without it).
    pub robots: Vec<Option<RobotMark>>,
    /// The source says what the controllers do (otherwise robots are drawn in a neutral
    /// colour and the legend says why).
    pub activity_known: bool,
}

/// Accumulates what a source sees at each control step into scenes: trails of the last
/// `trail_s` seconds and the marks of targets found within [`FOUND_MARK_S`].
#[derive(Debug, Clone)]
pub struct SceneBuilder {
    stage: Stage,
    trail_s: f64,
    time_s: f64,
    /// Per robot: (time, x, y), oldest first.
    trails: Vec<VecDeque<(f64, f64, f64)>>,
    poses: Vec<Option<Pose2>>,
    targets: Vec<TargetMark>,
    /// (x, y, time found).
    found: Vec<(f64, f64, f64)>,
    jumps: u64,
}

impl SceneBuilder {
    /// `trail_s`: how much of its past path each robot drags behind it (0: none).
    pub fn new(stage: Stage, trail_s: f64) -> Self {
        Self {
            stage,
            trail_s: if trail_s.is_finite() {
                trail_s.max(0.0)
            } else {
                0.0
            },
            time_s: 0.0,
            trails: Vec::new(),
            poses: Vec::new(),
            targets: Vec::new(),
            found: Vec::new(),
            jumps: 0,
        }
    }

    pub fn stage(&self) -> &Stage {
        &self.stage
    }

    /// The targets at `time_s`. A target (by index) that moved since the last call has
    /// been found: its old place gets a mark. A changed number of targets (a new scenario
    /// phase) replaces the set without marks.
    pub fn set_targets(&mut self, time_s: f64, targets: &[TargetMark]) {
        if targets.len() == self.targets.len() {
            for (old, new) in self.targets.iter().zip(targets) {
                let moved = (old.x_m - new.x_m).hypot(old.y_m - new.y_m);
                if moved > TARGET_MOVED_M {
                    self.found.push((old.x_m, old.y_m, time_s));
                    self.jumps += 1;
                }
            }
        }
        self.targets.clear();
        self.targets.extend_from_slice(targets);
    }

    /// Targets seen to jump so far (the count of finds when the source has no better one).
    pub fn jumps(&self) -> u64 {
        self.jumps
    }

    /// Every robot's pose at `time_s` (`None`: not known at this step; the last pose
    /// stays). Non-finite poses are the source's to refuse; here they are skipped.
    pub fn step(&mut self, time_s: f64, poses: &[Option<Pose2>]) {
        self.time_s = time_s;
        if self.trails.len() < poses.len() {
            self.trails.resize(poses.len(), VecDeque::new());
            self.poses.resize(poses.len(), None);
        }
        for (i, pose) in poses.iter().enumerate() {
            let Some(p) = pose
                .filter(|p| p.x_m.is_finite() && p.y_m.is_finite() && p.heading_rad.is_finite())
            else {
                continue;
            };
            self.poses[i] = Some(p);
            let trail = &mut self.trails[i];
            trail.push_back((time_s, p.x_m, p.y_m));
            while trail
                .front()
                .is_some_and(|&(t, _, _)| t < time_s - self.trail_s - 1e-9)
            {
                trail.pop_front();
            }
        }
        self.found.retain(|&(_, _, t)| time_s - t <= FOUND_MARK_S);
    }

    /// The frame at the last step: `activities[i]` is robot `i`'s (when the source knows).
    pub fn scene(&self, activities: Option<&[Option<Activity>]>, caption: Caption) -> Scene {
        let robots = self
            .poses
            .iter()
            .zip(&self.trails)
            .enumerate()
            .map(|(i, (pose, trail))| {
                pose.map(|pose| RobotMark {
                    pose,
                    activity: activities.and_then(|a| a.get(i).copied().flatten()),
                    trail: trail.iter().map(|&(_, x, y)| (x, y)).collect(),
                })
            })
            .collect();
        Scene {
            stage: self.stage,
            caption,
            targets: self.targets.clone(),
            found: self
                .found
                .iter()
                .map(|&(x_m, y_m, t)| FoundMark {
                    x_m,
                    y_m,
                    age_s: (self.time_s - t).max(0.0),
                })
                .collect(),
            robots,
            activity_known: activities.is_some(),
        }
    }
}

/// What evaluation `index_in_iteration` of an iteration is for, given the PSO's order.
pub fn evaluation_purpose(config: &ExperimentConfig, index_in_iteration: u32) -> &'static str {
    use epuck_interfaces::config::EvaluationOrder;
    match (config.pso.evaluation_order, index_in_iteration) {
        (EvaluationOrder::PersonalBestFirst, 0) | (EvaluationOrder::PositionFirst, 1) => {
            "personal bests"
        }
        _ => "new positions",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use epuck_interfaces::robot::Phase;

    fn stage() -> Stage {
        Stage::of(&ExperimentConfig::default())
    }

    fn at(x_m: f64, y_m: f64) -> Option<Pose2> {
        Some(Pose2 {
            x_m,
            y_m,
            heading_rad: 0.0,
        })
    }

    #[test]
    fn stage_comes_from_the_configuration() {
        let mut c = ExperimentConfig::default();
        c.world.arena.width_m = 6.0;
        c.world.emission.found_radius_m = 0.2;
        let s = Stage::of(&c);
        assert_eq!((s.arena_width_m, s.arena_height_m), (6.0, 4.0));
        assert_eq!(s.found_distance_m, 0.2);
        assert_eq!(s.body_radius_m, c.world.geometry.body_radius_m);
        // The field: noise mean far away, capped near a target.
        let t = [TargetMark {
            x_m: 1.0,
            y_m: 1.0,
            power: 10.0,
        }];
        let far = s.mean_intensity(&t, 5.0, 3.9);
        assert!((far - 10.0 * (2.0 / std::f64::consts::PI).sqrt()).abs() < 1.0);
        assert_eq!(s.mean_intensity(&t, 1.0, 1.0), 255.0);
    }

    #[test]
    fn trails_keep_the_last_seconds_and_found_targets_leave_a_mark() {
        let mut b = SceneBuilder::new(stage(), 1.0);
        let t0 = [TargetMark {
            x_m: 2.0,
            y_m: 2.0,
            power: 10.0,
        }];
        b.set_targets(0.0, &t0);
        for k in 0..40 {
            let t = k as f64 * 0.064;
            b.step(t, &[at(0.5 + 0.01 * k as f64, 0.5), None]);
        }
        // The target jumps: found at its old place.
        let t1 = [TargetMark { x_m: 3.0, ..t0[0] }];
        b.set_targets(2.56, &t1);
        b.step(2.56, &[at(0.9, 0.5), at(1.0, 1.0)]);
        let activity = [
            Some(Activity {
                phase: Phase::Turning,
                following: Some(1),
            }),
            None,
        ];
        let s = b.scene(Some(&activity), Caption::default());
        assert_eq!(s.robots.len(), 2);
        let r0 = s.robots[0].as_ref().unwrap();
        // 1 s of trail at 64 ms: 16 samples plus the current one.
        assert!((15..=17).contains(&r0.trail.len()), "{}", r0.trail.len());
        assert_eq!(r0.trail.last(), Some(&(0.9, 0.5)));
        assert_eq!(r0.activity.unwrap().phase, Phase::Turning);
        assert_eq!(s.robots[1].as_ref().unwrap().trail.len(), 1);
        assert_eq!(s.targets, t1);
        assert_eq!(s.found.len(), 1);
        assert_eq!((s.found[0].x_m, s.found[0].age_s), (2.0, 0.0));
        assert_eq!(b.jumps(), 1);
        // The mark goes after FOUND_MARK_S; a new phase (other count) leaves none.
        b.step(2.56 + FOUND_MARK_S + 0.1, &[at(0.9, 0.5), None]);
        b.set_targets(5.0, &[t0[0], t0[0]]);
        assert!(b.scene(None, Caption::default()).found.is_empty());
        assert_eq!(b.jumps(), 1);
    }
}
