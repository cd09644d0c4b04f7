//! The simulator node without DDS: world state → messages ([`convert`]), the command side of
//! the stepping protocol ([`lockstep`]), the world with its experiment clock ([`session`]),
//! who reads what ([`links`]), every message of a step ([`outbox`]), and what a run
//! reports ([`Summary`]). Unit-tested without a
//! participant; [`super::dds`] only moves messages between these and the topics.

pub mod convert;
pub mod links;
pub mod lockstep;
pub mod outbox;
pub mod session;

use std::time::{Duration, Instant};

use serde::Serialize;

use super::settings::{AnswersBy, Mode};

/// What the run did, printed at exit (`--summary-json`) and kept in `launch.json`.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Summary {
    pub robots: usize,
    pub mode: Option<Mode>,
    pub domain_id: u16,
    pub steps: u64,
    pub sim_time_s: f64,
    /// Wall time of the stepping loop (after the start wait).
    pub wall_s: f64,
    pub steps_per_s: f64,
    pub real_time_factor: f64,
    /// Wall seconds from node start until DDS entities existed.
    pub setup_s: f64,
    /// Wall seconds from node start until every robot was connected (`cmd_vel` has a
    /// publisher or sent a command, and `odom` has a subscriber); absent if that never
    /// happened.
    pub all_connected_after_s: Option<f64>,
    /// Wall seconds spent in the start wait (`--wait-for-robots`).
    pub start_wait_s: f64,
    /// Of those, wall seconds spent once the robots were connected, waiting for no new
    /// match (`--settle-s`).
    pub settle_s: f64,
    pub connected_at_start: usize,
    pub connected_at_end: usize,
    pub answers: u64,
    pub stale_commands: u64,
    pub rejected_commands: u64,
    pub malformed_messages: u64,
    pub timed_out_steps: u64,
    pub late_robot_steps: u64,
    /// Times a robot stopped being waited for (`--give-up-after-steps`).
    pub given_up: u64,
    /// Which robots were given up on, and when (the first [`Summary::MAX_EVENTS`]).
    pub robots_lost: Vec<RobotEvent>,
    /// Which robots given up on sent commands again, and when (the first
    /// [`Summary::MAX_EVENTS`]).
    pub robots_returned: Vec<RobotEvent>,
    /// Events beyond [`Summary::MAX_EVENTS`], counted only.
    pub robot_events_not_listed: u64,
    pub write_errors: u64,
    /// Wall seconds spent making and writing messages, waiting for commands, and stepping
    /// the world.
    pub publish_s: f64,
    pub wait_s: f64,
    pub world_s: f64,
    /// CPU seconds (user + system, all threads) of this process over the whole run.
    pub cpu_s: Option<f64>,
    pub targets_found: u64,
    pub iteration: u64,
    pub interrupted: bool,
}

/// A robot given up on, or back, at a step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RobotEvent {
    pub robot: usize,
    pub step: u64,
    pub sim_time_s: f64,
    pub iteration: u64,
}

impl RobotEvent {
    /// Robot `robot` at `session`'s current step.
    pub fn at(robot: usize, session: &session::Session) -> Self {
        Self {
            robot,
            step: session.world().steps(),
            sim_time_s: session.world().time_s(),
            iteration: session.iteration(),
        }
    }
}

impl Summary {
    /// Events listed in the summary; more are only counted (a robot that flaps between
    /// answering and not must not grow the summary without bound).
    pub const MAX_EVENTS: usize = 10_000;

    pub fn record_lost(&mut self, e: RobotEvent) {
        if self.robots_lost.len() < Self::MAX_EVENTS {
            self.robots_lost.push(e);
        } else {
            self.robot_events_not_listed += 1;
        }
    }

    pub fn record_returned(&mut self, e: RobotEvent) {
        if self.robots_returned.len() < Self::MAX_EVENTS {
            self.robots_returned.push(e);
        } else {
            self.robot_events_not_listed += 1;
        }
    }
}

/// Lockstep: does a command count as the answer to the step published at `published_at`
/// (ns since the epoch)? With [`AnswersBy::SourceTime`] only if it was sent at or after
/// that publish; without a source timestamp, or outside lockstep, when it arrives.
pub fn is_answer(answers_by: AnswersBy, published_at: Option<i64>, sent_at: Option<i64>) -> bool {
    match (answers_by, published_at, sent_at) {
        (AnswersBy::SourceTime, Some(p), Some(sent)) => sent >= p,
        _ => true,
    }
}

/// The real-time factor shown on `/swarm/status`: simulated seconds per wall second over
/// the last second of wall time (over the whole run during its first 64 steps).
#[derive(Debug, Clone)]
pub struct RealTimeFactor {
    control_step_s: f64,
    started: Instant,
    window: (Instant, u64),
    value: f64,
}

impl RealTimeFactor {
    const WINDOW: Duration = Duration::from_secs(1);

    pub fn new(control_step_s: f64, now: Instant) -> Self {
        Self {
            control_step_s,
            started: now,
            window: (now, 0),
            value: 0.0,
        }
    }

    /// After step `steps` ended at `now`.
    pub fn update(&mut self, steps: u64, now: Instant) {
        let since = now.duration_since(self.window.0);
        if since >= Self::WINDOW {
            self.value = steps.saturating_sub(self.window.1) as f64 * self.control_step_s
                / since.as_secs_f64();
            self.window = (now, steps);
        } else if steps < 64 {
            let wall = now.duration_since(self.started).as_secs_f64().max(1e-9);
            self.value = steps as f64 * self.control_step_s / wall;
        }
    }

    pub fn value(&self) -> f64 {
        self.value
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn answers_and_the_real_time_factor() {
        assert!(is_answer(AnswersBy::SourceTime, Some(10), Some(10)));
        assert!(!is_answer(AnswersBy::SourceTime, Some(10), Some(9)));
        assert!(is_answer(AnswersBy::SourceTime, Some(10), None));
        assert!(is_answer(AnswersBy::Arrival, Some(10), Some(9)));
        assert!(is_answer(AnswersBy::SourceTime, None, Some(9)));
        let t0 = Instant::now();
        let mut r = RealTimeFactor::new(0.064, t0);
        r.update(10, t0 + Duration::from_millis(64));
        assert!((r.value() - 10.0).abs() < 1e-9);
        r.update(100, t0 + Duration::from_secs(2));
        assert!((r.value() - 100.0 * 0.064 / 2.0).abs() < 1e-9);
        r.update(110, t0 + Duration::from_millis(2500));
        assert!((r.value() - 3.2).abs() < 1e-9, "kept until the next window");
    }
}
