//! Lockstep with the full swarm: 50 robots, each answered by a controller stand-in over DDS
//! (one ros2-client participant with 50 `cmd_vel` publishers, answering every robot's
//! odometry with a command of its own). Checks the protocol (every robot awaited, every
//! step answered, every command applied to its robot) and prints the figures: steps per
//! second and the time until every robot was connected. The second test also subscribes to
//! every sensor topic of every robot (550 readers, as 50 search nodes would), so the
//! simulator really delivers everything it publishes.
//!
//! Run inside the private network namespace:
//! `tools/netns-run cargo test -p epuck_sim --features ros --test node_lockstep -- --nocapture`.

use std::cell::Cell;
use std::rc::Rc;
use std::time::{Duration, Instant};

use epuck_interfaces::msg::RosMessageType;
use epuck_interfaces::msg::epuck::RelativeLocalisation;
use epuck_interfaces::msg::geometry_msgs::{Twist, Vector3};
use epuck_interfaces::msg::nav_msgs::Odometry;
use epuck_interfaces::msg::sensor_msgs::{Illuminance, Range};
use futures::StreamExt;
use futures::stream::SelectAll;
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, QosProfile,
};
use serde::de::DeserializeOwned;
use test_support::ros_env::require_private_netns;
use test_support::sim_node::Sim;

/// The simulator node binary `Sim` starts.
const SIM_NODE: &str = env!("CARGO_BIN_EXE_epuck_sim_node");

const ROBOTS: usize = 50;
/// The two tests measure: run them one at a time.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());
const STEPS: u64 = 400;

fn qos() -> QosProfile {
    epuck_sim::node::dds::reader_qos(false)
}

/// Subscribe to `<ns>/<name>` and count what arrives, in a task of its own.
fn count<M: RosMessageType + DeserializeOwned + 'static>(
    node: &mut Node,
    ns: &str,
    name: &str,
    counter: Rc<Cell<u64>>,
) {
    let t = node
        .create_topic(
            &Name::new(ns, name).unwrap(),
            MessageTypeName::new(M::PACKAGE, M::NAME),
            &qos(),
        )
        .unwrap();
    let sub = node.create_subscription::<M>(&t, Some(qos())).unwrap();
    tokio::task::spawn_local(async move {
        let mut s = Box::pin(sub.async_stream());
        while let Some(m) = s.next().await {
            m.expect("undecodable sample");
            counter.set(counter.get() + 1);
        }
    });
}

fn run_swarm(subscribe_everything: bool, domain: u16) {
    require_private_netns();
    let _one_at_a_time = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let sim = Sim::start(
        SIM_NODE,
        domain,
        &[
            "--robots",
            &ROBOTS.to_string(),
            "--seed",
            "8",
            "--wait-for-robots",
            &ROBOTS.to_string(),
            "--settle-s",
            "1",
            "--steps",
            &STEPS.to_string(),
            "--progress-s",
            "2",
        ],
    );
    let started = Instant::now();
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_time()
        .build()
        .unwrap();
    let local = tokio::task::LocalSet::new();
    // Robot i is told to drive and turn at speeds of its own, so a mix-up would show.
    let command = |i: usize| Twist {
        linear: Vector3::new(0.02 + 0.001 * i as f64, 0.0, 0.0),
        angular: Vector3::new(0.0, 0.0, 0.5 - 0.02 * i as f64),
    };
    let received = Rc::new(Cell::new(0u64));
    let (answered, last) = local.block_on(&rt, async {
        let context = Context::with_options(ContextOptions::new().domain_id(domain)).unwrap();
        let mut node = context
            .new_node(
                NodeName::new("/", "controllers").unwrap(),
                NodeOptions::new().enable_rosout(false),
            )
            .unwrap();
        let spinner = node.spinner().unwrap();
        tokio::task::spawn_local(async move {
            let _ = spinner.spin().await;
        });
        let mut pubs = Vec::new();
        let mut subs = Vec::new();
        for i in 0..ROBOTS {
            let ns = format!("/epuck_{i}");
            let t = node
                .create_topic(
                    &Name::new(&ns, "cmd_vel").unwrap(),
                    MessageTypeName::new(Twist::PACKAGE, Twist::NAME),
                    &qos(),
                )
                .unwrap();
            pubs.push(node.create_publisher::<Twist>(&t, Some(qos())).unwrap());
            if subscribe_everything {
                count::<Illuminance>(&mut node, &ns, "intensity", received.clone());
                for k in 0..8 {
                    count::<Range>(&mut node, &ns, &format!("ps{k}"), received.clone());
                }
                count::<RelativeLocalisation>(
                    &mut node,
                    &ns,
                    "relative_localisation",
                    received.clone(),
                );
            }
            let t = node
                .create_topic(
                    &Name::new(&ns, "odom").unwrap(),
                    MessageTypeName::new(Odometry::PACKAGE, Odometry::NAME),
                    &qos(),
                )
                .unwrap();
            subs.push(
                node.create_subscription::<Odometry>(&t, Some(qos()))
                    .unwrap(),
            );
        }
        let mut streams = SelectAll::new();
        for (i, s) in subs.iter().enumerate() {
            streams.push(Box::pin(s.async_stream().map(move |m| (i, m))));
        }
        let mut answered = vec![0u64; ROBOTS];
        let mut last: Vec<Option<Odometry>> = vec![None; ROBOTS];
        let step_of = |o: &Odometry| (o.header.stamp.as_nanos() / 64_000_000) as u64;
        loop {
            // Discovery first (up to the simulator's start timeout), then 5 s per message.
            let patience = if last.iter().all(Option::is_none) {
                40
            } else {
                5
            };
            match tokio::time::timeout(Duration::from_secs(patience), streams.next()).await {
                Ok(Some((i, Ok((odom, _))))) => {
                    if step_of(&odom) < STEPS {
                        pubs[i].publish(command(i)).unwrap();
                        answered[i] += 1;
                    }
                    last[i] = Some(odom);
                    if last
                        .iter()
                        .all(|o| o.as_ref().is_some_and(|o| step_of(o) >= STEPS))
                    {
                        break;
                    }
                }
                Ok(Some((i, Err(e)))) => panic!("odom of robot {i}: {e}"),
                Ok(None) => panic!("streams ended"),
                Err(_) => break, // the simulator stopped
            }
            assert!(
                started.elapsed() < Duration::from_secs(100),
                "took too long"
            );
        }
        // Let the sensor streams drain.
        tokio::time::sleep(Duration::from_millis(300)).await;
        (answered, last)
    });
    let out = sim.wait(Duration::from_secs(40));
    assert!(out.status.success(), "{}", out.stderr);
    let s = out.json();
    eprintln!("summary: {s}");
    eprintln!(
        "lockstep, {ROBOTS} robots answered by one ros2-client participant{}: {:.0} steps/s \
         ({:.1}x real time), all connected after {:.2} s (start wait {:.2} s); per step: \
         publish {:.2} ms, wait for commands {:.2} ms, world {:.3} ms; simulator CPU {:.2} s in {:.2} s wall; {} sensor messages received",
        if subscribe_everything {
            " also subscribed to every sensor topic"
        } else {
            ""
        },
        s["steps_per_s"].as_f64().unwrap(),
        s["real_time_factor"].as_f64().unwrap(),
        s["all_connected_after_s"].as_f64().unwrap_or(f64::NAN),
        s["start_wait_s"].as_f64().unwrap(),
        1e3 * s["publish_s"].as_f64().unwrap() / STEPS as f64,
        1e3 * s["wait_s"].as_f64().unwrap() / STEPS as f64,
        1e3 * s["world_s"].as_f64().unwrap() / STEPS as f64,
        s["cpu_s"].as_f64().unwrap_or(f64::NAN),
        s["wall_s"].as_f64().unwrap(),
        received.get(),
    );
    assert_eq!(s["steps"], STEPS);
    assert_eq!(
        s["connected_at_start"], ROBOTS,
        "the start wait let the run begin early"
    );
    assert!(s["all_connected_after_s"].is_number());
    // Once they are connected, the simulator waits until no new match came for
    // `--settle-s` before the first step.
    assert!(
        s["settle_s"].as_f64().unwrap() >= 1.0,
        "started {} s after the robots were connected, before 1 s without a new match",
        s["settle_s"]
    );
    // Every robot answered every step it saw, and every step was answered by all.
    assert!(
        answered.iter().all(|&a| a == STEPS),
        "answers per robot: {answered:?}"
    );
    let timed_out = s["timed_out_steps"].as_u64().unwrap();
    assert!(
        timed_out <= STEPS / 50,
        "{timed_out} of {STEPS} steps timed out: {s}"
    );
    assert_eq!(s["rejected_commands"], 0);
    assert_eq!(s["malformed_messages"], 0);
    assert_eq!(s["write_errors"], 0);
    // Each robot ran its own command: its last odometry twist is what it was told.
    for (i, o) in last.iter().enumerate() {
        let o = o.as_ref().unwrap();
        let t = command(i);
        assert!(
            (o.twist.twist.linear.x - t.linear.x).abs() < 1e-12,
            "robot {i}"
        );
        assert!(
            (o.twist.twist.angular.z - t.angular.z).abs() < 1e-12,
            "robot {i}"
        );
    }
    if subscribe_everything {
        // Reliable delivery of 10 sensor topics × 50 robots × (STEPS + 1) steps, from the
        // moment every reader was matched (the start wait checks odom readers only).
        let expected = (ROBOTS as u64) * 10 * (STEPS + 1);
        assert!(
            received.get() >= expected * 95 / 100,
            "received {} of {expected} sensor messages",
            received.get()
        );
    }
}

#[test]
fn fifty_robots_step_in_lockstep() {
    run_swarm(false, 31);
}

#[test]
fn fifty_robots_step_in_lockstep_with_every_topic_subscribed() {
    run_swarm(true, 32);
}
