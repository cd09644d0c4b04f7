//! Error type of the crate.

use thiserror::Error;

/// Everything that can go wrong in the PSO core.
///
/// The core never panics on bad input from the outside world (a robot's
/// fitness measurement, a neighbour's broadcast, a configuration file): it
/// returns one of these and leaves its state untouched.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum PsoError {
    /// A setting of the adapter (evaluation length, intensity limit, timeout) or a
    /// particle's shape is out of its admissible range.
    #[error("invalid PSO parameter `{name}`: {reason}")]
    InvalidParameter {
        /// Name of the offending field.
        name: &'static str,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// A fitness value was NaN or infinite. Accepting it would poison the
    /// running mean of the personal best for ever (§4.1 re-evaluation).
    #[error("fitness value is not finite")]
    NonFiniteFitness,
    /// A vector (position, neighbourhood best, broadcast personal best) does
    /// not have the swarm's number of dimensions.
    #[error("dimension mismatch: expected {expected}, got {actual}")]
    DimensionMismatch {
        /// Dimensions of the particle / parameters.
        expected: usize,
        /// Dimensions actually supplied.
        actual: usize,
    },
    /// A vector handed to the update (e.g. a neighbour's personal best)
    /// contains NaN or infinite components.
    #[error("vector contains non-finite components")]
    NonFiniteVector,
    /// A swarm must contain at least one particle.
    #[error("swarm size must be at least 1")]
    EmptySwarm,
    /// A count (RNGs, fitness values) does not match the swarm size.
    #[error("expected {expected} {what}, got {actual}")]
    CountMismatch {
        /// What was counted ("RNGs", "personal-best fitness values", ...).
        what: &'static str,
        /// Swarm size.
        expected: usize,
        /// Number supplied.
        actual: usize,
    },
    /// A particle index is not smaller than the swarm size.
    #[error("particle index {index} out of range for swarm of size {size}")]
    IndexOutOfRange {
        /// Requested index.
        index: usize,
        /// Swarm size.
        size: usize,
    },
    /// The PSO's part of the configuration ([`crate::PsoParams`], a neighbourhood name)
    /// was rejected.
    #[error(transparent)]
    Config(#[from] epuck_interfaces::config::ConfigError),
}
