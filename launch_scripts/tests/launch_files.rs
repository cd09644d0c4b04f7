//! The ROS 2 launch file and parameter YAML (for users with a ROS 2 install) against the
//! launcher: the same executables, node names, namespaces, flags and parameters as
//! `swarm launch` ([`launch_scripts::launch::plan`]). No DDS.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

use clap::CommandFactory;
use epuck_interfaces::ros_args::params_from_yaml;
use launch_scripts::experiment::ExperimentConfig;
use launch_scripts::launch::plan::{self, NAMESPACE_PREFIX};

fn read(rel: &str) -> String {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A `Node(...)` call: (package, executable, name) and the `--flags` it passes.
type LaunchedNode = ((String, String, String), BTreeSet<String>);

/// The `Node(...)` calls of the launch file: (package, executable, name) and the
/// `--flags` in each call's text.
fn launch_nodes(text: &str) -> Vec<LaunchedNode> {
    let field = |chunk: &str, key: &str| -> String {
        let start = chunk
            .find(&format!("{key}=\""))
            .unwrap_or_else(|| panic!("no {key}= in {chunk}"))
            + key.len()
            + 2;
        chunk[start..start + chunk[start..].find('"').unwrap()].to_string()
    };
    text.split("Node(")
        .skip(1)
        .map(|chunk| {
            let chunk = &chunk[..chunk.find("))").unwrap_or(chunk.len())];
            let flags = chunk
                .split('"')
                .filter(|s| s.starts_with("--"))
                .map(str::to_string)
                .collect();
            (
                (
                    field(chunk, "package"),
                    field(chunk, "executable"),
                    field(chunk, "name"),
                ),
                flags,
            )
        })
        .collect()
}

fn long_flags(cmd: clap::Command) -> BTreeSet<String> {
    cmd.get_arguments()
        .filter_map(|a| a.get_long())
        .map(|l| format!("--{l}"))
        .collect()
}

#[test]
fn the_launch_file_starts_the_launchers_nodes_with_flags_the_binaries_have() {
    let text = read("launch/swarm.launch.py");
    let config = ExperimentConfig::default();
    let planned: BTreeSet<(String, String, String)> = plan::plan(&config)
        .iter()
        .map(|n| (n.package.into(), n.executable.into(), n.name.into()))
        .collect();
    let nodes = launch_nodes(&text);
    let launched: BTreeSet<_> = nodes.iter().map(|(k, _)| k.clone()).collect();
    assert_eq!(launched, planned, "launch file vs plan");

    // Namespaces /<prefix>_<i> and the default swarm size.
    assert!(
        text.contains(&format!("NAMESPACE_PREFIX = \"{NAMESPACE_PREFIX}\"")),
        "namespace prefix"
    );
    assert!(text.contains("ns = \"/%s_%d\" % (NAMESPACE_PREFIX, i)"));
    let robots = config.world.robots.to_string();
    assert!(
        text.contains(&format!("\"robots\", default_value=\"{robots}\"")),
        "default robots {robots}"
    );
    assert!(text.contains(&format!(
        "\"iterations\", default_value=\"{}\"",
        config.iterations
    )));
    let p = plan::plan(&config);
    assert!(
        p.iter()
            .filter(|n| n.package != "epuck_sim")
            .all(|n| n.namespace.starts_with(&format!("/{NAMESPACE_PREFIX}_"))),
        "plan namespaces"
    );

    // Every flag the file passes exists on that executable.
    check_flags(&nodes, &experiment_flags(&text));
}

/// The `--flags` of the `experiment = ...` list that every node of a launch file gets.
fn experiment_flags(text: &str) -> BTreeSet<String> {
    let start = text
        .find("experiment = (")
        .expect("the launch file builds one `experiment` list of flags for every node");
    let chunk = &text[start..start + text[start..].find("]\n").expect("end of the list")];
    chunk
        .split('"')
        .filter(|s| s.starts_with("--"))
        .map(str::to_string)
        .collect()
}

/// Every flag a launch file passes exists on that executable, and so does every flag of
/// its `experiment` list (`shared`), which every node gets.
fn check_flags(nodes: &[LaunchedNode], shared: &BTreeSet<String>) {
    assert!(
        shared.contains("--config") && shared.contains("--seed"),
        "{shared:?}"
    );
    let flags: BTreeMap<&str, BTreeSet<String>> = [
        (
            "epuck_sim_node",
            long_flags(epuck_sim::node::Args::command()),
        ),
        (
            "epuck_relay_node",
            long_flags(epuck_sim::relay::Args::command()),
        ),
        (
            "epuck_search_node",
            long_flags(epuck_search::node::Args::command()),
        ),
        (
            "pso_adapter_node",
            long_flags(pso_adapter::node::Args::command()),
        ),
    ]
    .into_iter()
    .collect();
    for ((_, exe, _), used) in nodes {
        let known = flags
            .get(exe.as_str())
            .unwrap_or_else(|| panic!("unknown executable {exe}"));
        for f in used.iter().chain(shared) {
            assert!(known.contains(f), "{exe} has no {f} (has {known:?})");
        }
    }
}

#[test]
fn the_real_robot_launch_file_swaps_the_simulator_for_relays_and_keeps_the_robot_nodes() {
    let sim = read("launch/swarm.launch.py");
    let real = read("launch/real_robots.launch.py");
    let config = ExperimentConfig::default();
    let planned: BTreeSet<(String, String, String)> = plan::plan(&config)
        .iter()
        .filter(|n| n.package != "epuck_sim")
        .map(|n| (n.package.into(), n.executable.into(), n.name.into()))
        .chain([(
            "epuck_sim".to_string(),
            "epuck_relay_node".to_string(),
            epuck_sim::relay::NODE_NAME.to_string(),
        )])
        .collect();
    let nodes = launch_nodes(&real);
    let launched: BTreeSet<_> = nodes.iter().map(|(k, _)| k.clone()).collect();
    assert_eq!(launched, planned, "real-robot launch file vs plan");
    check_flags(&nodes, &experiment_flags(&real));
    assert!(real.contains(&format!("NAMESPACE_PREFIX = \"{NAMESPACE_PREFIX}\"")));
    assert!(real.contains("ns = \"/%s_%d\" % (NAMESPACE_PREFIX, i)"));
    // The search and adapter nodes are started exactly as with the simulator.
    for exe in ["epuck_search_node", "pso_adapter_node"] {
        let call = |text: &str| {
            let (_, after) = text
                .split_once(&format!("executable=\"{exe}\""))
                .unwrap_or_else(|| panic!("no {exe}"));
            after[..after.find("))").unwrap()].to_string()
        };
        assert_eq!(
            call(&real),
            call(&sim),
            "{exe} differs between the launch files"
        );
    }
}

#[test]
fn the_parameter_file_gives_the_search_nodes_the_planned_parameters() {
    let yaml = read("config/search_params.yaml");
    let config = ExperimentConfig::default();
    for node in plan::plan(&config)
        .iter()
        .filter(|n| n.executable == "epuck_search_node")
    {
        let got: BTreeMap<String, f64> = params_from_yaml(&yaml, &node.namespace, node.name)
            .unwrap()
            .into_iter()
            .map(|(k, v)| {
                let x = v.as_f64().unwrap_or_else(|| panic!("{k}: {v:?}"));
                (k, x)
            })
            .collect();
        let want: BTreeMap<String, f64> = node
            .parameters
            .iter()
            .map(|(k, v)| (k.to_string(), *v))
            .collect();
        assert_eq!(got, want, "{}", node.namespace);
    }
}

#[test]
fn the_launch_files_are_valid_python() {
    for name in ["swarm.launch.py", "real_robots.launch.py"] {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("launch")
            .join(name);
        let out = std::process::Command::new("python3")
            .args(["-c", "import ast, sys; ast.parse(open(sys.argv[1]).read())"])
            .arg(&path)
            .output()
            .expect("python3 is needed to check the launch file's syntax");
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

/// The RViz config shows what the simulator publishes: fixed frame `odom` (the frame of the
/// TF tree's root and of the markers), the TF tree, `/swarm/markers`, and per-robot
/// displays only on topics of the simulator's table with the matching type.
#[test]
fn the_rviz_config_shows_the_simulators_frames_and_topics() {
    use epuck_sim::node::core::convert::ODOM_FRAME;
    use epuck_sim::node::core::links::OutTopic;
    let text = read("rviz/swarm.rviz");
    let config: serde_json::Value = serde_saphyr::from_str(&text).expect("the RViz config is YAML");
    let manager = &config["Visualization Manager"];
    assert_eq!(manager["Global Options"]["Fixed Frame"], ODOM_FRAME);
    // Every display, groups flattened.
    fn displays(list: &serde_json::Value, out: &mut Vec<serde_json::Value>) {
        for d in list.as_array().into_iter().flatten() {
            if d["Class"] == "rviz_common/Group" {
                displays(&d["Displays"], out);
            } else {
                out.push(d.clone());
            }
        }
    }
    let mut all = Vec::new();
    displays(&manager["Displays"], &mut all);
    let class = |c: &str| all.iter().filter(|d| d["Class"] == c).count();
    assert_eq!(class("rviz_default_plugins/TF"), 1);
    assert!(class("rviz_default_plugins/Odometry") >= 1);
    assert_eq!(class("rviz_default_plugins/Range"), 8);
    for d in &all {
        let Some(topic) = d["Topic"]["Value"].as_str() else {
            continue;
        };
        let want = match d["Class"].as_str().unwrap() {
            "rviz_default_plugins/MarkerArray" => {
                assert_eq!(topic, "/swarm/markers");
                continue;
            }
            "rviz_default_plugins/Odometry" => vec![OutTopic::Odom],
            "rviz_default_plugins/Range" => (0..8).map(OutTopic::Ps).collect(),
            other => panic!("display {other} on {topic} is not checked"),
        };
        let (ns, base) = topic.rsplit_once('/').unwrap();
        assert!(
            ns.starts_with(&format!("/{NAMESPACE_PREFIX}_")),
            "{topic} is not a robot's"
        );
        let t = OutTopic::named(base).unwrap_or_else(|| panic!("{topic}: no such topic"));
        assert!(want.contains(&t), "{topic} shown by {}", d["Class"]);
        assert_eq!(d["Topic"]["Reliability Policy"], "Reliable", "{topic}");
    }
}
