//! What one step publishes: every robot's topics, `/clock`, `/tf`, the status, markers
//! and the unresponsive set, each also handed to the [`Tap`] when recording.

use epuck_interfaces::dds::{self as shared, TapTopic, WarnCounter};
use epuck_interfaces::msg::builtin_interfaces::Time;
use epuck_interfaces::msg::epuck::UnresponsiveRobots;
use epuck_interfaces::proximity::IrInverse;

use super::{Pace, Run, Tapped};
use crate::node::core::RobotEvent;
use crate::node::core::convert::{self, RobotFrames, StatusFields};
use crate::node::core::links::OutTopic;
use crate::node::core::outbox::{self, StepInputs, StepMessage, StepTopic};
use crate::node::core::session::Session;

/// A lockstep step timed out: count it, and say which robots are no longer waited for.
pub(super) fn report_timeout(
    run: &mut Run<'_>,
    session: &Session,
    awaited: usize,
    waited: std::time::Duration,
) {
    let mut gone = Vec::new();
    let late = run.board.time_out_reporting(&mut gone);
    let o = &run.settings.options;
    for i in gone {
        let event = RobotEvent::at(i, session);
        run.e.base.log.warn(|| {
            format!(
                "{}: no command for {} steps in a row (step {}, sim {:.2} s, iteration {}); robot lost: no longer waited for, stands still until it sends one",
                run.settings.robot_namespace(i),
                o.give_up_after_steps,
                event.step,
                event.sim_time_s,
                event.iteration
            )
        });
        run.summary.record_lost(event);
    }
    let timed_out = run.board.counters().timed_out_steps;
    if WarnCounter::logs(timed_out) {
        run.e.base.log.warn(|| {
            format!(
                "step {}: {late} of {awaited} robots late after {} ms; they keep their last command (timed-out steps so far: {timed_out})",
                session.world().steps(),
                waited.as_millis(),
            )
        });
    }
}

impl Run<'_> {
    /// After a step: if robots were given up on or came back, say so and publish the set on
    /// `/swarm/unresponsive_robots`.
    pub(super) fn publish_unresponsive_if_changed(&mut self, session: &Session) {
        let Some(returned) = self.board.take_change() else {
            return;
        };
        for i in returned {
            let event = RobotEvent::at(i, session);
            self.e.base.log.info(|| {
                format!(
                    "{}: commands again (step {}, sim {:.2} s, iteration {}); robot rejoined: waited for again",
                    self.settings.robot_namespace(i),
                    event.step,
                    event.sim_time_s,
                    event.iteration
                )
            });
            self.summary.record_returned(event);
        }
        let world = session.world();
        let msg = UnresponsiveRobots {
            stamp: Time::from_secs_f64(world.time_s()),
            step: world.steps(),
            robots: self.board.given_up().map(|i| i as u32).collect(),
        };
        let tapped = &self.e.tapped;
        tapped.record(
            tapped.unresponsive,
            shared::time_ns(convert::sim_time(world)),
            &msg,
        );
        if let Err(err) = self.e.unresponsive.publish(msg) {
            self.failed_write("/swarm/unresponsive_robots", &err);
        }
    }

    /// Write `/clock`, `/tf`, every read per-robot topic, `/swarm/status` and, when due,
    /// `/swarm/markers` for the current step ([`outbox::step_messages`]; `frames[i]`: robot
    /// `i`'s frames).
    pub(super) fn publish_step(
        &mut self,
        session: &Session,
        frames: &[RobotFrames],
        inverse: Option<&IrInverse>,
        pace: &mut Pace,
    ) {
        let (e, run) = (self.e, self);
        let inputs = StepInputs {
            frames,
            inverse,
            status: StatusFields::of(session, pace.rtf.value()),
            markers_period_steps: run.settings.options.markers_every_steps,
        };
        let (links, write) = (&run.links, &mut run.write);
        let on_dds = |t: StepTopic| match t {
            StepTopic::Tf => links.tf_wanted(),
            StepTopic::Robot(i, t) => links.wanted(i, t),
            StepTopic::Clock | StepTopic::Status | StepTopic::Markers => true,
        };
        let tapped = &e.tapped;
        let sim_ns = shared::time_ns(convert::sim_time(session.world()));
        let wanted = |t: StepTopic| on_dds(t) || tapped.of(t).is_some();
        outbox::step_messages(session.world(), &inputs, wanted, |topic, message| {
            if let Some(id) = tapped.of(topic) {
                record_step_message(tapped, id, sim_ns, &message);
            }
            if !on_dds(topic) {
                return;
            }
            let result = match (topic, message) {
                (_, StepMessage::Clock(m)) => {
                    e.clock.publish(m).map_err(|e| ("/clock", format!("{e:?}")))
                }
                (_, StepMessage::Tf(m)) => e.tf.publish(m).map_err(|e| ("/tf", format!("{e:?}"))),
                (_, StepMessage::Status(m)) => e
                    .status
                    .publish(m)
                    .map_err(|e| ("/swarm/status", format!("{e:?}"))),
                (_, StepMessage::Markers(m)) => e
                    .markers
                    .publish(m)
                    .map_err(|e| ("/swarm/markers", format!("{e:?}"))),
                (StepTopic::Robot(i, _), StepMessage::Odom(m)) => e.robots[i]
                    .odom
                    .publish(m)
                    .map_err(|e| ("odom", format!("{e:?}"))),
                (StepTopic::Robot(i, _), StepMessage::Intensity(m)) => e.robots[i]
                    .intensity
                    .publish(m)
                    .map_err(|e| ("intensity", format!("{e:?}"))),
                (StepTopic::Robot(i, OutTopic::Ps(k)), StepMessage::Range(m)) => e.robots[i].ps[k]
                    .publish(m)
                    .map_err(|e| ("ps", format!("{e:?}"))),
                (StepTopic::Robot(i, _), StepMessage::RelativeLocalisation(m)) => e.robots[i]
                    .relative_localisation
                    .publish(m)
                    .map_err(|e| ("relative_localisation", format!("{e:?}"))),
                (StepTopic::Robot(i, _), StepMessage::Observation(m)) => e.robots[i]
                    .observation
                    .publish(m)
                    .map_err(|e| ("observation", format!("{e:?}"))),
                (t, _) => Err(("a topic", format!("no writer for {t:?}"))),
            };
            if let Err((what, err)) = result {
                write.warn(&e.base.log, || format!("publishing {what}: {err}"));
            }
        });
    }
}

/// A step's message, recorded through the tap.
fn record_step_message(tapped: &Tapped, id: TapTopic, sim_ns: u64, message: &StepMessage) {
    let id = Some(id);
    match message {
        StepMessage::Clock(m) => tapped.record(id, sim_ns, m),
        StepMessage::Tf(m) => tapped.record(id, sim_ns, m),
        StepMessage::Odom(m) => tapped.record(id, sim_ns, m),
        StepMessage::Intensity(m) => tapped.record(id, sim_ns, m),
        StepMessage::Range(m) => tapped.record(id, sim_ns, m),
        StepMessage::RelativeLocalisation(m) => tapped.record(id, sim_ns, m),
        StepMessage::Observation(m) => tapped.record(id, sim_ns, m),
        StepMessage::Status(m) => tapped.record(id, sim_ns, m),
        StepMessage::Markers(m) => tapped.record(id, sim_ns, m),
    }
}
