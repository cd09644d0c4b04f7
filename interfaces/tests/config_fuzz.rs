//! The configuration loader against arbitrary input (issue #10): random bytes, and the
//! default file with one value replaced by a random one. Every input must give a
//! configuration or an error, never a panic, and an accepted configuration must pass
//! validation. The number of inputs tried is printed (`--nocapture` shows it).

use std::sync::atomic::{AtomicUsize, Ordering};

use epuck_interfaces::config::ExperimentConfig;
use proptest::prelude::*;

static TRIED: AtomicUsize = AtomicUsize::new(0);
static ACCEPTED: AtomicUsize = AtomicUsize::new(0);

/// Values to put in place of any one value of the default file.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:?}")),
        any::<i64>().prop_map(|v| v.to_string()),
        any::<u64>().prop_map(|v| v.to_string()),
        Just("nan".to_string()),
        Just("-inf".to_string()),
        Just("1e308".to_string()),
        Just("18446744073709551615".to_string()),
        "\"[a-z_:./-]{0,12}\"",
        prop::collection::vec(any::<f64>(), 0..12).prop_map(|v| format!("{v:?}")),
        Just("[]".to_string()),
        Just("{}".to_string()),
        Just("true".to_string()),
    ]
}

fn check(text: &str) {
    TRIED.fetch_add(1, Ordering::Relaxed);
    if let Ok(config) = ExperimentConfig::from_toml(text) {
        config.validate().expect("from_toml validates");
        ACCEPTED.fetch_add(1, Ordering::Relaxed);
    }
}

/// Both properties, 2000 cases each, then the count of inputs tried.
#[test]
fn the_loader_never_panics_on_arbitrary_input() {
    use proptest::test_runner::{Config, TestRunner};
    let config = Config {
        cases: 2000,
        failure_persistence: None,
        ..Config::default()
    };
    let default = ExperimentConfig::default().to_toml();
    let lines: Vec<&str> = default.lines().collect();
    let with_value: Vec<usize> = (0..lines.len())
        .filter(|&i| lines[i].contains(" = "))
        .collect();

    let mut runner = TestRunner::new(config.clone());
    runner
        .run(&prop::collection::vec(any::<u8>(), 0..512), |bytes| {
            check(&String::from_utf8_lossy(&bytes));
            Ok(())
        })
        .unwrap();
    let mut runner = TestRunner::new(config);
    runner
        .run(&(any::<prop::sample::Index>(), value()), |(line, v)| {
            let k = with_value[line.index(with_value.len())];
            let key = lines[k].split(" = ").next().unwrap_or_default();
            let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            out[k] = format!("{key} = {v}");
            check(&out.join("\n"));
            Ok(())
        })
        .unwrap();
    let tried = TRIED.load(Ordering::Relaxed);
    println!(
        "configuration loader: {tried} inputs tried, {} accepted, none panicked",
        ACCEPTED.load(Ordering::Relaxed)
    );
    assert!(tried >= 4000, "{tried}");
}
