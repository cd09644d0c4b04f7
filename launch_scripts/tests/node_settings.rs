//! One configuration, read in one place: every node binary given the experiment's file
//! (and the flags `swarm.launch.py` passes) derives exactly the settings `swarm launch`
//! builds as values from the same file, and every binary refuses a file with an unknown
//! key in any section, naming the key and the file. No DDS: the binaries' own settings
//! functions (what their `main` calls) are called with their argv.

use std::path::Path;

use clap::Parser;
use epuck_interfaces::config::ExperimentConfig;
use epuck_interfaces::node_settings::NodeSettings;
use epuck_interfaces::ros_args::RosArgs;
use launch_scripts::launch::plan::{self, Stepping};

/// An experiment that differs from the defaults in every section.
const EXPERIMENT: &str = r#"
seed = 77
iterations = 3
evaluation_s = 9.6
neighbourhood = "ring:2"
between_evaluations = "respawn"

[scenario]
name = "two-phases"
phases = [{ from_iteration = 0, targets = 2, power = 4.0 },
          { from_iteration = 2, targets = 5, power = 8.0 }]

[world]
robots = 7
control_step_s = 0.032

[world.arena]
width_m = 3.0
height_m = 2.5

[world.emission]
noise_sigma = 4.0
max_intensity = 200.0

[world.proximity]
response = [[0.0, 3000.0, 0.0], [0.04, 100.0, 0.01], [0.06, 60.0, 0.0]]

[controller]
forward_speed_m_s = 0.08
control_step_s = 0.032
obstacle_threshold = 220.0
keep_bearing_on_equal = false

[param_ranges]
rl_range_m = [0.0, 2.5]

[pso]
inertia = 0.7
velocity_limit = 0.4
"#;

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

fn argv<'a>(exe: &'a str, args: &[&'a str]) -> Vec<&'a str> {
    std::iter::once(exe).chain(args.iter().copied()).collect()
}

#[test]
fn every_node_binary_derives_what_the_launcher_derives() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "experiment.toml", EXPERIMENT);
    let config = ExperimentConfig::load(Path::new(&file)).unwrap();
    assert_ne!(config.world, ExperimentConfig::default().world);
    let robots = config.world.robots.to_string();
    let iterations = config.iterations.to_string();
    let seed = config.seed.to_string();
    // What swarm.launch.py gives every node.
    let experiment = [
        "--config",
        file.as_str(),
        "--robots",
        robots.as_str(),
        "--iterations",
        iterations.as_str(),
        "--seed",
        seed.as_str(),
    ];
    let none = RosArgs::default();

    // The simulator, with the start and stepping the launcher uses (a process per robot).
    let stepping = Stepping {
        lockstep_timeout: std::time::Duration::from_millis(200),
        start_timeout: std::time::Duration::from_secs(60),
        settle: std::time::Duration::from_secs_f64(epuck_sim::node::settings::DEFAULT_SETTLE_S),
        start_delay: std::time::Duration::ZERO,
    };
    let launcher = plan::sim_settings(&config, 0, stepping, false).unwrap();
    let mut flags = vec![
        "--wait-for-robots",
        robots.as_str(),
        "--wait-for-readers",
        "observation:2",
        "--start-timeout-s",
        "60",
        "--progress-s",
        "0",
    ];
    flags.extend(experiment);
    let args = epuck_sim::node::Args::try_parse_from(argv("epuck_sim_node", &flags)).unwrap();
    let binary = epuck_sim::node::Settings::from_args(&args, &none, None).unwrap();
    assert_eq!(binary, launcher);
    assert_eq!(binary.world, config.world);
    assert_eq!(binary.world_seed, config.world_seed());
    assert_eq!(binary.steps, Some(3 * 2 * 300));

    for i in [0, 3, 6] {
        let id = i.to_string();
        let mut flags = vec!["--robot-id", id.as_str(), "--no-parameter-services"];
        flags.extend(experiment);
        let args =
            epuck_search::node::Args::try_parse_from(argv("epuck_search_node", &flags)).unwrap();
        let binary = epuck_search::node::Settings::from_args(&args, &none, None).unwrap();
        assert_eq!(
            binary,
            plan::search_settings(&config, i, 0, false, false).unwrap()
        );
        assert_eq!(binary.controller, config.controller_config());
        assert_eq!(binary.seed, 77);

        let mut flags = vec!["--robot-id", id.as_str(), "--fitness-from", "observation"];
        flags.extend(experiment);
        let args =
            pso_adapter::node::Args::try_parse_from(argv("pso_adapter_node", &flags)).unwrap();
        let binary = pso_adapter::node::Settings::from_args(&args, &none, None).unwrap();
        let timeout = pso_adapter::node::Options::default().neighbour_timeout_s;
        assert_eq!(
            binary,
            plan::adapter_settings(&config, i, 0, false, timeout).unwrap()
        );
        assert_eq!(binary.setup.pso, config.pso);
        assert_eq!(binary.setup.ranges, config.param_ranges);
        assert_eq!(binary.setup.max_intensity, 200.0);

        let mut flags = vec!["--robot-id", id.as_str()];
        flags.extend(experiment);
        let args =
            epuck_sim::relay::Args::try_parse_from(argv("epuck_relay_node", &flags)).unwrap();
        let binary = epuck_sim::relay::Settings::from_args(&args, &none, None).unwrap();
        assert_eq!(binary.proximity, config.world.proximity);
    }
}

#[test]
fn every_node_binary_refuses_an_unknown_key_in_any_section() {
    let dir = tempfile::tempdir().unwrap();
    for (section, key) in [
        ("", "iteratons"),
        ("[world]\n", "robotz"),
        ("[world.emission]\n", "noise"),
        ("[world.proximity]\n", "table"),
        (
            "[scenario]\nname = \"x\"\nphases = [{ from_iteration = 0, targets = 1, power = 1.0 }]\n",
            "colour",
        ),
        ("[controller]\n", "speed"),
        ("[param_ranges]\n", "step"),
        ("[pso]\n", "ww"),
    ] {
        let file = write(dir.path(), "bad.toml", &format!("{section}{key} = 1\n"));
        let flags = ["--robot-id", "0", "--config", file.as_str()];
        let none = RosArgs::default();
        let errors = [
            epuck_sim::node::Settings::from_args(
                &epuck_sim::node::Args::try_parse_from(argv("x", &flags[2..])).unwrap(),
                &none,
                None,
            )
            .unwrap_err()
            .to_string(),
            epuck_search::node::Settings::from_args(
                &epuck_search::node::Args::try_parse_from(argv("x", &flags)).unwrap(),
                &none,
                None,
            )
            .unwrap_err()
            .to_string(),
            pso_adapter::node::Settings::from_args(
                &pso_adapter::node::Args::try_parse_from(argv("x", &flags)).unwrap(),
                &none,
                None,
            )
            .unwrap_err()
            .to_string(),
            epuck_sim::relay::Settings::from_args(
                &epuck_sim::relay::Args::try_parse_from(argv("x", &flags)).unwrap(),
                &none,
                None,
            )
            .unwrap_err()
            .to_string(),
            ExperimentConfig::load(Path::new(&file))
                .unwrap_err()
                .to_string(),
        ];
        for e in errors {
            assert!(
                e.contains(&format!("unknown field `{key}`")) && e.contains("bad.toml"),
                "{section}{key}: {e}"
            );
        }
    }
}
