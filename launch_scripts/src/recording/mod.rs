//! Recording a run as a rosbag2 bag (MCAP storage, `epuck_interfaces::bag`), and playing
//! one back:
//!
//! - [`topics`]: the topics our launch publishes (name, type, writer QoS), the one list the
//!   recorders and the in-process bag use, and topic selection by pattern;
//! - [`in_process`]: `swarm adapt --record`, the bag an in-process run would have produced
//!   over DDS, written by a [`Watcher`](crate::experiment::watch::Watcher) from the same
//!   message code the simulator node uses;
//! - [`dds`]: `swarm record` and `swarm launch --record`, a DDS node that records what it
//!   receives, CDR bytes as they came off the wire, in simulated time;
//! - [`replay`]: `swarm replay`, a bag published back onto DDS with `/clock`.
//!
//! Times in our bags are simulated time in nanoseconds (`/clock`), so a bag of a 100-
//! iteration run spans 0 to 24 000 s whatever the wall time was.

pub mod dds;
pub mod in_process;
pub mod replay;
pub mod topics;

use std::collections::BTreeSet;

/// Which PSO iterations to record (`--record`): `all`, or a list of iterations and ranges
/// such as `0,99` or `0-4,50`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum IterationSelection {
    All,
    Some(BTreeSet<usize>),
}

impl IterationSelection {
    /// Parse `spec` for a run of `iterations` iterations; iterations beyond the run, empty
    /// items and reversed ranges are errors naming them.
    pub fn parse(spec: &str, iterations: usize) -> Result<Self, String> {
        let spec = spec.trim();
        if spec == "all" {
            return Ok(Self::All);
        }
        let mut chosen = BTreeSet::new();
        for item in spec.split(',') {
            let item = item.trim();
            let (from, to) = match item.split_once('-') {
                Some((a, b)) => (a.trim(), b.trim()),
                None => (item, item),
            };
            let parse = |s: &str| {
                s.parse::<usize>().map_err(|_| {
                    format!(
                        "--record: {item:?} is not an iteration or a range (use e.g. 0,99 or \
                         0-4 or all)"
                    )
                })
            };
            let (from, to) = (parse(from)?, parse(to)?);
            if from > to {
                return Err(format!("--record: the range {item:?} runs backwards"));
            }
            if to >= iterations {
                return Err(format!(
                    "--record: iteration {to} is beyond the run ({iterations} iterations, \
                     0..={})",
                    iterations.saturating_sub(1)
                ));
            }
            chosen.extend(from..=to);
        }
        Ok(Self::Some(chosen))
    }

    pub fn contains(&self, iteration: usize) -> bool {
        match self {
            Self::All => true,
            Self::Some(set) => set.contains(&iteration),
        }
    }

    /// How many of a run's `iterations` are chosen.
    pub fn count(&self, iterations: usize) -> usize {
        match self {
            Self::All => iterations,
            Self::Some(set) => set.len(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iteration_selections_parse_and_refuse() {
        assert_eq!(
            IterationSelection::parse("all", 5),
            Ok(IterationSelection::All)
        );
        let s = IterationSelection::parse("0, 2-3", 5).unwrap();
        assert!(s.contains(0) && !s.contains(1) && s.contains(2) && s.contains(3));
        assert_eq!(s.count(5), 3);
        for (bad, why) in [
            ("5", "beyond the run"),
            ("3-1", "backwards"),
            ("", "not an iteration"),
            ("0,,1", "not an iteration"),
            ("x", "not an iteration"),
            ("-1", "not an iteration"),
        ] {
            let e = IterationSelection::parse(bad, 5).unwrap_err();
            assert!(e.contains(why), "{bad}: {e}");
        }
    }
}
