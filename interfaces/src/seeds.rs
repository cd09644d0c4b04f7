//! Seed derivation: every random stream of a run comes from the run's master seed, a stream
//! name and an index, so a run is reproducible whatever order (or thread, or process) its
//! parts run in: the ROS 2 nodes derive their own streams from the master seed and their
//! robot index exactly as the in-process run does.

/// The random streams of one adaptation run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Stream {
    /// The world: placement, emission noise, target respawns, sensor noise.
    World = 1,
    /// One per robot: the controller's random bearings.
    Controller = 2,
    /// One per robot: the particle's initialisation and PSO draws.
    Particle = 3,
    /// One per run of a reproduction grid: the run's master seed.
    Run = 4,
    /// Fault injection (`swarm launch --fail-robots`): which robots fail.
    Faults = 5,
}

/// SplitMix64 finaliser: a bijective 64-bit mix with good avalanche.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of stream `stream`, item `index`, of the run with master seed `master`.
pub fn derive(master: u64, stream: Stream, index: u64) -> u64 {
    mix(mix(mix(master) ^ stream as u64) ^ index)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_and_indices_differ() {
        let mut seen = std::collections::HashSet::new();
        for master in 0..4 {
            for stream in [
                Stream::World,
                Stream::Controller,
                Stream::Particle,
                Stream::Run,
                Stream::Faults,
            ] {
                for index in 0..50 {
                    assert!(seen.insert(derive(master, stream, index)));
                }
            }
        }
        assert_eq!(derive(9, Stream::World, 0), derive(9, Stream::World, 0));
    }
}
