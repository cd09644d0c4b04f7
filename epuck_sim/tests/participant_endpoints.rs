//! Many endpoints in one participant, as in a one-process launch (every robot's nodes share
//! the simulator's participant).
//!
//! - A DataReader or DataWriter holds no socketpair unless someone registers it with a mio
//!   poll (the rustdds patch in `third_party/rustdds/src/mio_source.rs`): upstream made one
//!   per reader and one per status channel, two descriptors each, ≈ 140 per robot, so a
//!   process under this machine's 20 000-file limit held ≈ 140 robots.
//! - Every reader still hears every writer on a shared topic, whichever of the two was
//!   created first, and each robot's own topic only its own writer: the poll channels that
//!   discovery registers (its built-in readers) are now made at registration.
//! - A HEARTBEAT meant for one reader is taken by that reader only (the rustdds patch in
//!   `third_party/rustdds/src/rtps/writer.rs`): upstream addressed the one a writer sends a
//!   newly matched reader, and the periodic one to readers behind, to every reader, so each
//!   reader of the writer in the participant answered with an ACKNACK, N^3 datagrams while
//!   N writers and N readers of one topic are created. Counted as the UDP datagrams this
//!   network namespace sends while the test's endpoints match.
//!
//! - A reader that matches a writer after the writer has sent still hears it, and one that
//!   leaves is no longer offered its samples (the rustdds patch in
//!   `third_party/rustdds/src/rtps/message_receiver.rs` caches which readers a writer's
//!   samples go to and updates that list at each match made or ended). Best effort, so
//!   nothing reaches a reader but through that list (no repairs addressed to it).
//!
//! Run inside the private network namespace:
//! `tools/netns-run cargo test -p epuck_sim --features ros --test participant_endpoints`.

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use epuck_interfaces::msg::geometry_msgs::{Twist, Vector3};
use futures::StreamExt;
use futures::stream::SelectAll;
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, QosProfile,
};
use test_support::ros_env::require_private_netns;

const DOMAIN: u16 = 77;
/// Writers and readers on the shared topic, created alternately.
const PAIRS: usize = 24;
/// Topics of one writer and one reader each, as a robot's own topics.
const PRIVATE_TOPICS: usize = 24;

/// UDP datagrams sent in this network namespace so far (`/proc/net/snmp`, `Udp:
/// OutDatagrams`).
fn udp_datagrams_sent() -> u64 {
    let snmp = std::fs::read_to_string("/proc/net/snmp").expect("/proc/net/snmp is readable");
    let mut udp = snmp.lines().filter(|l| l.starts_with("Udp: "));
    let (names, values) = (udp.next().unwrap(), udp.next().unwrap());
    let column = names
        .split_whitespace()
        .position(|n| n == "OutDatagrams")
        .expect("Udp: OutDatagrams in /proc/net/snmp");
    values
        .split_whitespace()
        .nth(column)
        .unwrap()
        .parse()
        .unwrap()
}

fn open_files() -> usize {
    std::fs::read_dir("/proc/self/fd")
        .expect("/proc/self/fd lists this process's open files")
        .count()
}

/// A sample that names its writer: linear x = the writer's index.
fn numbered(index: usize) -> Twist {
    Twist {
        linear: Vector3::new(index as f64, 0.0, 0.0),
        angular: Vector3::new(0.0, 0.0, 0.0),
    }
}

fn qos() -> QosProfile {
    epuck_sim::node::dds::reader_qos(false)
}

/// A participant on `domain` with one node `name` (no rosout), to make endpoints in.
fn test_node(domain: u16, name: &str) -> (Context, Node) {
    let context = Context::with_options(ContextOptions::new().domain_id(domain)).unwrap();
    let node = context
        .new_node(
            NodeName::new("/", name).unwrap(),
            NodeOptions::new().enable_rosout(false),
        )
        .unwrap();
    (context, node)
}

#[test]
fn endpoints_cost_no_file_descriptors_and_all_match() {
    require_private_netns();
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_time()
        .build()
        .unwrap();
    rt.block_on(async {
        let (_context, mut node) = test_node(DOMAIN, "endpoints");
        let twist = MessageTypeName::new(Twist::PACKAGE, Twist::NAME);
        let before = open_files();
        let sent_before = udp_datagrams_sent();
        let shared = node
            .create_topic(&Name::new("/", "shared").unwrap(), twist.clone(), &qos())
            .unwrap();
        let mut writers = Vec::new();
        let mut readers = Vec::new();
        for i in 0..PAIRS {
            // Alternate which comes first, so both orders of creation are matched.
            if i % 2 == 0 {
                writers.push(node.create_publisher::<Twist>(&shared, Some(qos())).unwrap());
                readers.push(node.create_subscription::<Twist>(&shared, Some(qos())).unwrap());
            } else {
                readers.push(node.create_subscription::<Twist>(&shared, Some(qos())).unwrap());
                writers.push(node.create_publisher::<Twist>(&shared, Some(qos())).unwrap());
            }
        }
        let mut private = Vec::new();
        for i in 0..PRIVATE_TOPICS {
            let t = node
                .create_topic(
                    &Name::new(&format!("/robot_{i}"), "private").unwrap(),
                    twist.clone(),
                    &qos(),
                )
                .unwrap();
            let w = node.create_publisher::<Twist>(&t, Some(qos())).unwrap();
            let r = node.create_subscription::<Twist>(&t, Some(qos())).unwrap();
            private.push((w, r));
        }
        let endpoints = 2 * PAIRS + 2 * PRIVATE_TOPICS;
        let grown = open_files().saturating_sub(before);
        // Upstream: 4 descriptors per reader (its poll channel and its status channel) and
        // 2 per writer, 288 here. A handful may come and go (the interface table, logs).
        assert!(
            grown < endpoints / 4,
            "{endpoints} endpoints opened {grown} file descriptors"
        );

        // Matching is done in the participant's event loop; let it finish before counting.
        tokio::time::sleep(Duration::from_secs(3)).await;
        // 1700-1850 measured here; 11 200 when HEARTBEATs for one reader went to all.
        let sent = udp_datagrams_sent() - sent_before;
        assert!(
            sent < 4000,
            "{sent} datagrams sent while {endpoints} endpoints in one participant matched"
        );

        // Every writer sends its index until every reader has heard every writer.
        let mut streams = SelectAll::new();
        for (r, reader) in readers.iter().enumerate() {
            streams.push(Box::pin(reader.async_stream().map(move |m| (r, m))));
        }
        let mut private_streams = SelectAll::new();
        for (i, (_, reader)) in private.iter().enumerate() {
            private_streams.push(Box::pin(reader.async_stream().map(move |m| (i, m))));
        }
        let mut heard = vec![BTreeSet::new(); PAIRS];
        let mut private_heard = BTreeSet::new();
        let deadline = Instant::now() + Duration::from_secs(60);
        while heard.iter().any(|h| h.len() < PAIRS) || private_heard.len() < PRIVATE_TOPICS {
            assert!(
                Instant::now() < deadline,
                "after 60 s: shared topic, writers heard per reader {:?}; private topics \
                 heard {}/{PRIVATE_TOPICS}",
                heard.iter().map(BTreeSet::len).collect::<Vec<_>>(),
                private_heard.len()
            );
            for (w, writer) in writers.iter().enumerate() {
                writer.async_publish(numbered(w)).await.unwrap();
            }
            for (i, (writer, _)) in private.iter().enumerate() {
                writer.async_publish(numbered(i)).await.unwrap();
            }
            let pause = tokio::time::sleep(Duration::from_millis(200));
            tokio::pin!(pause);
            loop {
                tokio::select! {
                    _ = &mut pause => break,
                    Some((r, m)) = streams.next() => {
                        let (m, _) = m.expect("a decodable sample");
                        heard[r].insert(m.linear.x as usize);
                    }
                    Some((i, m)) = private_streams.next() => {
                        let (m, _) = m.expect("a decodable sample");
                        assert_eq!(m.linear.x as usize, i, "robot_{i}/private got another's sample");
                        private_heard.insert(i);
                    }
                }
            }
        }
    });
}

/// Publish `sample` from `writer` every 50 ms until `reader` hears it (or 20 s pass).
async fn heard_within(
    writer: &ros2_client::Publisher<Twist>,
    reader: &ros2_client::Subscription<Twist>,
    sample: usize,
) -> bool {
    let mut stream = Box::pin(reader.async_stream());
    let deadline = Instant::now() + Duration::from_secs(20);
    while Instant::now() < deadline {
        writer.async_publish(numbered(sample)).await.unwrap();
        let pause = tokio::time::sleep(Duration::from_millis(50));
        tokio::pin!(pause);
        loop {
            tokio::select! {
                _ = &mut pause => break,
                Some(m) = stream.next() => {
                    if m.expect("a decodable sample").0.linear.x as usize == sample {
                        return true;
                    }
                }
            }
        }
    }
    false
}

#[test]
fn readers_that_come_late_hear_a_writer_that_has_sent() {
    require_private_netns();
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_time()
        .build()
        .unwrap();
    rt.block_on(async {
        let (_context, mut node) = test_node(DOMAIN + 1, "late_readers");
        let twist = MessageTypeName::new(Twist::PACKAGE, Twist::NAME);
        let qos = epuck_interfaces::dds::best_effort_reader(10);
        let topic = node
            .create_topic(&Name::new("/", "late").unwrap(), twist, &qos)
            .unwrap();
        let writer = node
            .create_publisher::<Twist>(&topic, Some(qos.clone()))
            .unwrap();
        let first = node
            .create_subscription::<Twist>(&topic, Some(qos.clone()))
            .unwrap();
        assert!(
            heard_within(&writer, &first, 1).await,
            "the first reader never heard the writer"
        );
        // The writer has sent: which readers its samples go to is now known (and cached).
        let second = node
            .create_subscription::<Twist>(&topic, Some(qos.clone()))
            .unwrap();
        assert!(
            heard_within(&writer, &second, 2).await,
            "a reader created after the writer had sent never heard it"
        );
        drop(first);
        let third = node
            .create_subscription::<Twist>(&topic, Some(qos.clone()))
            .unwrap();
        assert!(
            heard_within(&writer, &third, 3).await,
            "a reader created after another left never heard the writer"
        );
        assert!(
            heard_within(&writer, &second, 4).await,
            "the second reader stopped hearing the writer when the first left"
        );
    });
}
