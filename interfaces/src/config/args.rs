//! The command-line side of the configuration (cargo feature `ros`, which brings clap): the
//! experiment file and the flags that override it, flattened into every program's flags
//! (`swarm adapt|launch|reproduce` and every node binary), so they all mean the same.

use std::path::PathBuf;

use super::{BetweenEvaluations, ConfigError, ExperimentConfig, Neighbourhood, Scenario};

/// The experiment file and the overrides of its size and length.
#[derive(Debug, Clone, Default, PartialEq, clap::Args)]
pub struct ExperimentFileArgs {
    /// The experiment's TOML file (`swarm config` prints one with every default); missing
    /// keys take the paper's values, unknown keys are errors.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Number of robots (= swarm size) [file: world.robots].
    #[arg(long)]
    pub robots: Option<usize>,
    /// PSO iterations, two evaluations each [file: iterations].
    #[arg(long)]
    pub iterations: Option<usize>,
    /// Length of one evaluation in simulated seconds [file: evaluation_s].
    #[arg(long, value_name = "SECONDS")]
    pub evaluation_s: Option<f64>,
    /// Between evaluations robots keep their places (keep) or are re-placed (respawn)
    /// [file: between_evaluations].
    #[arg(long, value_name = "MODE")]
    pub between_evaluations: Option<BetweenEvaluations>,
}

impl ExperimentFileArgs {
    /// The file (or the defaults) with the flags applied, not yet validated.
    pub fn read(&self) -> Result<ExperimentConfig, ConfigError> {
        let mut c = match &self.config {
            Some(path) => ExperimentConfig::read(path)?,
            None => ExperimentConfig::default(),
        };
        if let Some(r) = self.robots {
            c.world.robots = r;
        }
        if let Some(i) = self.iterations {
            c.iterations = i;
        }
        if let Some(e) = self.evaluation_s {
            c.evaluation_s = e;
        }
        if let Some(b) = self.between_evaluations {
            c.between_evaluations = b;
        }
        Ok(c)
    }
}

/// [`ExperimentFileArgs`] plus the seed, the neighbourhood and the scenario: one run.
#[derive(Debug, Clone, Default, PartialEq, clap::Args)]
pub struct ExperimentArgs {
    #[command(flatten)]
    pub file: ExperimentFileArgs,
    /// Master seed [file: seed].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Particle neighbourhood: lbest, ibest, gbest or ring:K [file: neighbourhood].
    #[arg(long, value_name = "NAME")]
    pub neighbourhood: Option<Neighbourhood>,
    /// Scenario: static (3 targets, P = 10) or non-static (§5) [file: scenario].
    #[arg(long, value_name = "NAME")]
    pub scenario: Option<String>,
}

impl ExperimentArgs {
    /// The file (or the defaults) with every flag applied, validated: the configuration
    /// the program runs.
    pub fn load(&self) -> Result<ExperimentConfig, ConfigError> {
        let mut c = self.file.read()?;
        if let Some(s) = self.seed {
            c.seed = s;
        }
        if let Some(n) = self.neighbourhood {
            c.neighbourhood = n;
        }
        if let Some(s) = &self.scenario {
            c.scenario = Scenario::named(s)?;
        }
        let checked = c.validate();
        match (&self.file.config, checked) {
            (_, Ok(())) => Ok(c),
            (Some(path), Err(e)) => Err(e.in_file(path)),
            (None, Err(e)) => Err(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        experiment: ExperimentArgs,
    }

    fn load(argv: &[&str]) -> Result<ExperimentConfig, ConfigError> {
        Cli::try_parse_from(std::iter::once("x").chain(argv.iter().copied()))
            .unwrap()
            .experiment
            .load()
    }

    #[test]
    fn flags_override_the_file_and_the_defaults() {
        assert_eq!(load(&[]).unwrap(), ExperimentConfig::default());
        let dir = std::env::temp_dir().join(format!("epuck_args_test_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("e.toml");
        std::fs::write(&path, "seed = 4\niterations = 7\n[world]\nrobots = 12\n").unwrap();
        let p = path.to_str().unwrap();
        let c = load(&["--config", p, "--robots", "5", "--neighbourhood", "lbest"]).unwrap();
        assert_eq!((c.seed, c.iterations, c.world.robots), (4, 7, 5));
        assert_eq!(c.neighbourhood, Neighbourhood::LBEST);
        let c = load(&["--config", p, "--seed", "9", "--scenario", "non-static"]).unwrap();
        assert_eq!((c.seed, c.scenario.name.as_str()), (9, "non-static"));
        // A flag that makes the file's configuration invalid names the file too.
        let err = load(&["--config", p, "--robots", "0"])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("e.toml") && err.contains("world.robots"),
            "{err}"
        );
        assert!(load(&["--scenario", "wobbly"]).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
