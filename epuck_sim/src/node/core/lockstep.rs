//! The command side of the stepping protocol, without DDS: the latest valid command of
//! every robot, which robots the current step waits for, and which of them have answered.
//!
//! Lockstep: after publishing the observations of step k the node calls
//! [`CommandBoard::begin_step`] with the robots that have a controller: those whose
//! `cmd_vel` has a publisher (discovery) or that have sent a command. Of these it waits for
//! all but the ones that missed `give_up_after` steps in a row (a controller that went
//! away, or a publisher that only speaks now and then, like a teleop); their next command
//! brings them back. A command counts as the answer to step k when it was *sent* after
//! the observations of step k were published (DDS source timestamp; a command without one
//! counts when it arrives). A command sent earlier — an answer to step k−1 still in
//! flight — still becomes the robot's latest command but does not count as an answer. The
//! node steps once every awaited robot has answered or the timeout passes; late robots
//! drive with their last command, robots that never sent one stand still, and so do robots
//! given up on (a dead controller must not leave its robot driving on for the rest of the
//! run). The set of robots given up on is what the node publishes on
//! `/swarm/unresponsive_robots` whenever it changes ([`CommandBoard::take_change`]).

use epuck_interfaces::robot::VelocityCommand;

use std::fmt;

/// Why a `cmd_vel` was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TwistError {
    /// `linear.x` or `angular.z` is NaN or infinite.
    NonFinite,
}

impl fmt::Display for TwistError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite => f.write_str("linear.x or angular.z is not finite"),
        }
    }
}

/// What happened to one received command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Received {
    /// Valid, and the robot's answer to the current step.
    Answer,
    /// Valid but sent before the current step's observations (still used as latest).
    Stale,
    /// Rejected (non-finite); the robot keeps its last valid command.
    Rejected(TwistError),
    /// No robot of that index.
    UnknownRobot,
}

/// Counters over the whole run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BoardCounters {
    pub answers: u64,
    pub stale: u64,
    pub rejected: u64,
    /// Steps that ended by timeout.
    pub timed_out_steps: u64,
    /// Sum over timed-out steps of the number of awaited robots that had not answered.
    pub late_robot_steps: u64,
    /// Times a robot stopped being waited for after `give_up_after` late steps in a row.
    pub given_up: u64,
}

pub struct CommandBoard {
    latest: Vec<VelocityCommand>,
    awaited: Vec<bool>,
    answered: Vec<bool>,
    /// Has sent a command (since it was last given up on).
    heard: Vec<bool>,
    /// Consecutive steps this robot was awaited and late.
    late_in_a_row: Vec<u32>,
    given_up: Vec<bool>,
    give_up_after: u32,
    outstanding: usize,
    counters: BoardCounters,
    /// The given-up set changed since [`Self::take_change`] was last called.
    changed: bool,
    /// Robots given up on that sent a command again, since [`Self::take_change`].
    returned: Vec<usize>,
}

impl CommandBoard {
    /// A board for `robots` robots that stops waiting for a robot after `give_up_after`
    /// consecutive late steps (at least 1).
    pub fn new(robots: usize, give_up_after: u32) -> Self {
        Self {
            latest: vec![VelocityCommand::STOP; robots],
            awaited: vec![false; robots],
            answered: vec![false; robots],
            heard: vec![false; robots],
            late_in_a_row: vec![0; robots],
            given_up: vec![false; robots],
            give_up_after: give_up_after.max(1),
            outstanding: 0,
            counters: BoardCounters::default(),
            changed: false,
            returned: Vec::new(),
        }
    }

    /// If the set of robots given up on changed since the last call: the robots that came
    /// back meanwhile (sent a command after being given up on). `None`: no change.
    pub fn take_change(&mut self) -> Option<Vec<usize>> {
        std::mem::take(&mut self.changed).then(|| std::mem::take(&mut self.returned))
    }

    /// Has robot `i` sent any command (since it was last given up on)?
    pub fn heard(&self, i: usize) -> bool {
        self.heard.get(i).copied().unwrap_or(false)
    }

    /// Robots not waited for any more because they missed too many steps.
    pub fn given_up(&self) -> impl Iterator<Item = usize> + '_ {
        self.given_up
            .iter()
            .enumerate()
            .filter_map(|(i, &g)| g.then_some(i))
    }

    pub fn robots(&self) -> usize {
        self.latest.len()
    }

    /// Start waiting for the answers to a new step from the robots that have a controller:
    /// `has_publisher(i)` (discovery) or a command received, minus those given up on.
    pub fn begin_step(&mut self, mut has_publisher: impl FnMut(usize) -> bool) {
        self.outstanding = 0;
        for i in 0..self.latest.len() {
            let a = !self.given_up[i] && (self.heard[i] || has_publisher(i));
            self.awaited[i] = a;
            self.answered[i] = false;
            self.outstanding += usize::from(a);
        }
    }

    /// Record a command of `robot`: its validated value (or why it was rejected) and whether
    /// it was sent after this step's observations.
    pub fn offer(
        &mut self,
        robot: usize,
        command: Result<VelocityCommand, TwistError>,
        sent_after_publish: bool,
    ) -> Received {
        if robot >= self.latest.len() {
            return Received::UnknownRobot;
        }
        self.heard[robot] = true;
        if std::mem::take(&mut self.given_up[robot]) {
            self.changed = true;
            self.returned.push(robot);
        }
        let cmd = match command {
            Ok(cmd) => cmd,
            Err(e) => {
                self.counters.rejected += 1;
                // An answer all the same: the controller did respond to this step, and a
                // robot whose controller sends garbage must not stall the whole swarm.
                if sent_after_publish {
                    self.mark_answered(robot);
                }
                return Received::Rejected(e);
            }
        };
        self.latest[robot] = cmd;
        if sent_after_publish {
            self.counters.answers += 1;
            self.mark_answered(robot);
            Received::Answer
        } else {
            self.counters.stale += 1;
            Received::Stale
        }
    }

    fn mark_answered(&mut self, robot: usize) {
        self.late_in_a_row[robot] = 0;
        if !self.answered[robot] {
            self.answered[robot] = true;
            if self.awaited[robot] {
                self.outstanding -= 1;
            }
        }
    }

    /// Every awaited robot has answered this step.
    pub fn complete(&self) -> bool {
        self.outstanding == 0
    }

    /// Awaited robots that have not answered yet.
    pub fn outstanding(&self) -> usize {
        self.outstanding
    }

    /// Close the step after a timeout: count the late robots, and give up on those late
    /// `give_up_after` times in a row (returned in `newly_given_up`).
    pub fn time_out(&mut self) -> usize {
        self.time_out_reporting(&mut Vec::new())
    }

    /// [`time_out`](Self::time_out), telling which robots were just given up on.
    pub fn time_out_reporting(&mut self, newly_given_up: &mut Vec<usize>) -> usize {
        let late = self.outstanding;
        if late > 0 {
            self.counters.timed_out_steps += 1;
            self.counters.late_robot_steps += late as u64;
        }
        for i in 0..self.latest.len() {
            if self.awaited[i] && !self.answered[i] {
                self.late_in_a_row[i] += 1;
                if self.late_in_a_row[i] >= self.give_up_after {
                    self.given_up[i] = true;
                    self.heard[i] = false;
                    self.late_in_a_row[i] = 0;
                    self.latest[i] = VelocityCommand::STOP;
                    self.counters.given_up += 1;
                    self.changed = true;
                    newly_given_up.push(i);
                }
            }
        }
        late
    }

    /// The commands the world steps with.
    pub fn commands(&self) -> &[VelocityCommand] {
        &self.latest
    }

    pub fn counters(&self) -> BoardCounters {
        self.counters
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn go(v: f64) -> Result<VelocityCommand, TwistError> {
        Ok(VelocityCommand {
            linear_m_s: v,
            angular_rad_s: 0.0,
        })
    }

    #[test]
    fn a_step_completes_when_every_awaited_robot_answered() {
        let mut b = CommandBoard::new(4, 5);
        b.begin_step(|i| i != 2);
        assert_eq!(b.outstanding(), 3);
        assert_eq!(b.offer(0, go(0.1), true), Received::Answer);
        assert_eq!(b.offer(0, go(0.2), true), Received::Answer);
        assert_eq!(b.outstanding(), 2, "a second answer is not another robot");
        assert_eq!(b.offer(2, go(0.3), true), Received::Answer);
        assert_eq!(b.outstanding(), 2, "robot 2 is not awaited");
        b.offer(1, go(0.0), true);
        assert!(!b.complete());
        b.offer(3, go(0.0), true);
        assert!(b.complete());
        assert_eq!(b.commands()[0].linear_m_s, 0.2, "the latest command wins");
        assert_eq!(b.commands()[2].linear_m_s, 0.3);
    }

    #[test]
    fn stale_commands_are_used_but_do_not_answer() {
        let mut b = CommandBoard::new(2, 5);
        b.begin_step(|_| true);
        assert_eq!(b.offer(1, go(0.05), false), Received::Stale);
        assert_eq!(b.outstanding(), 2);
        assert_eq!(b.commands()[1].linear_m_s, 0.05);
        assert_eq!(b.time_out(), 2);
        assert_eq!(b.counters().timed_out_steps, 1);
        assert_eq!(b.counters().late_robot_steps, 2);
        assert_eq!(b.counters().stale, 1);
    }

    #[test]
    fn late_robots_keep_their_last_command_and_silent_ones_stand_still() {
        let mut b = CommandBoard::new(3, 5);
        b.begin_step(|_| true);
        b.offer(0, go(0.1), true);
        b.time_out();
        b.begin_step(|_| true);
        b.time_out();
        assert_eq!(b.commands()[0].linear_m_s, 0.1);
        assert_eq!(b.commands()[1], VelocityCommand::STOP);
    }

    #[test]
    fn rejected_and_unknown_commands_change_nothing_but_counters() {
        let mut b = CommandBoard::new(2, 5);
        b.begin_step(|_| true);
        b.offer(0, go(0.1), true);
        b.begin_step(|_| true);
        assert!(matches!(
            b.offer(0, Err(TwistError::NonFinite), true),
            Received::Rejected(_)
        ));
        assert_eq!(b.commands()[0].linear_m_s, 0.1);
        assert_eq!(b.outstanding(), 1, "a rejected answer is still an answer");
        assert_eq!(b.offer(7, go(1.0), true), Received::UnknownRobot);
        assert_eq!(b.counters().rejected, 1);
    }

    #[test]
    fn a_robot_that_sent_a_command_is_awaited_without_a_publisher() {
        let mut b = CommandBoard::new(3, 5);
        b.begin_step(|_| false);
        assert!(b.complete());
        b.offer(1, go(0.1), false);
        b.begin_step(|_| false);
        assert_eq!(b.outstanding(), 1);
        assert!(b.heard(1) && !b.heard(0));
    }

    #[test]
    fn silent_robots_are_given_up_on_and_come_back_with_a_command() {
        let mut b = CommandBoard::new(2, 3);
        let mut gone = Vec::new();
        for _ in 0..2 {
            b.begin_step(|i| i == 0);
            assert_eq!(b.outstanding(), 1);
            b.time_out_reporting(&mut gone);
        }
        assert!(gone.is_empty());
        // An answer resets the count.
        b.begin_step(|i| i == 0);
        b.offer(0, go(0.1), true);
        assert!(b.complete());
        for _ in 0..3 {
            b.begin_step(|i| i == 0);
            b.time_out_reporting(&mut gone);
        }
        assert_eq!(gone, vec![0]);
        assert_eq!(b.counters().given_up, 1);
        assert_eq!(b.given_up().collect::<Vec<_>>(), vec![0]);
        b.begin_step(|i| i == 0);
        assert!(
            b.complete(),
            "given up: not waited for despite its publisher"
        );
        assert_eq!(
            b.commands()[0],
            VelocityCommand::STOP,
            "a robot given up on stands still"
        );
        assert_eq!(
            b.take_change(),
            Some(vec![]),
            "the set changed: robot 0 left"
        );
        assert_eq!(b.take_change(), None);
        b.offer(0, go(0.2), false);
        b.begin_step(|i| i == 0);
        assert_eq!(b.outstanding(), 1, "a command brings it back");
        assert_eq!(b.given_up().count(), 0);
        assert_eq!(b.take_change(), Some(vec![0]), "robot 0 came back");
        assert_eq!(b.commands()[0].linear_m_s, 0.2);
    }

    #[test]
    fn nobody_awaited_is_complete_at_once() {
        let mut b = CommandBoard::new(3, 5);
        b.begin_step(|_| false);
        assert!(b.complete());
        assert_eq!(b.time_out(), 0);
        assert_eq!(b.counters().timed_out_steps, 0);
    }
}
