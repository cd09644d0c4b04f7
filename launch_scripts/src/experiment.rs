//! The in-process experiment driver: configuration, the adaptation loop, and what a run
//! writes to disk.

pub mod adaptation;
pub mod config;
pub mod record;
pub mod stats;

pub use adaptation::{
    Adaptation, AdaptationError, BestFound, Evaluation, EvaluationProfile, IterationOutcome,
};
pub use config::{AdaptationConfig, BetweenEvaluations, ConfigError};
pub use record::{BestParticle, IterationRow, RunRecorder, Summary, iterations_bar, println_above};
