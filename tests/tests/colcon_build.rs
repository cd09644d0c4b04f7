//! The repository builds the ROS 2 way: one `colcon build` of the whole repository (every
//! ROS package colcon finds in it) with colcon from PyPI, `interfaces` (epuck_interfaces)
//! with ament_cmake and the Rust packages with colcon-ros-cargo (`cargo ament-build`).
//!
//! The build goes into a temporary directory (colcon's build, install and log bases, its
//! COLCON_HOME and the `.cargo/config.toml` that colcon-ros-cargo writes into colcon's
//! working directory), so nothing is written into the source tree; the test checks that
//! `Cargo.lock` and the repository root are left as they were (cargo runs with `--locked`).
//! Asserted: colcon exits 0; the install tree has exactly the expected packages (so the
//! internal crates `swarm_tests` and `test_support` are not: `tests/COLCON_IGNORE` and
//! `tests/support/COLCON_IGNORE`, as colcon-cargo identifies every workspace member itself);
//! every executable of a Rust ROS package is installed as `lib/<package>/<name>`, including the
//! ones that need the cargo feature `ros` (`epuck_sim_node`, ...), is executable and answers
//! `--help`; the Python module epuck_interfaces.msg imports with the venv's rclpy after
//! sourcing `install/setup.sh`, comes from this install tree and serialises every message of
//! `interfaces/msg`.
//!
//! The feature `ros` is not a default feature: every ament_cargo package whose Cargo.toml
//! declares it gets the package-specific colcon argument `cargo-args: [--features, ros]`
//! through a generated `colcon.meta` (read by colcon-metadata); a single `--cargo-args
//! --features ros` for all packages would fail on the packages without that feature.
//!
//! Build time: the dependencies are built without optimisation (`--config
//! profile.dev.package."*".opt-level=0`; the programs are only asked for `--help`), and the
//! Rust packages' intermediate artifacts (compiled dependencies) go to one
//! persistent cargo build directory shared by all of them, `CARGO_TARGET_TMPDIR/colcon-cargo-build`
//! (under this workspace's target directory; `CARGO_BUILD_BUILD_DIR`, cargo >= 1.91), while
//! colcon's per-package `--target-dir` stays in the temporary build base, where cargo puts the
//! final binaries that `cargo ament-build` installs. The first run compiles everything (minutes);
//! later runs rebuild only what changed, and most of their time is the CMake build of
//! `interfaces`.
//!
//! Needs the venv made by `tools/ros-venv` (`tools/test` makes it first) at `$ROS_VENV`
//! (default: `.venv-ros` at the workspace root). Fails, not skips, without it. Runs the built
//! nodes' `--help`, so run it inside `tools/netns-run` as `tools/test` does.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::io::Read;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::thread;
use std::time::{Duration, Instant};

use serde_json::{Value, json};

/// Every ROS package of the repository (colcon package names).
const EXPECTED_PACKAGES: [&str; 5] = [
    "epuck_interfaces",
    "epuck_sim",
    "epuck_search",
    "pso_adapter",
    "launch_scripts",
];

/// Executables that must be installed whatever the cargo metadata says.
const REQUIRED_EXECUTABLES: [(&str, &str); 2] =
    [("epuck_sim", "epuck_sim_node"), ("launch_scripts", "swarm")];

/// The cargo feature that switches a package's ROS 2 node on.
const ROS_FEATURE: &str = "ros";

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("workspace root")
        .to_path_buf()
}

fn ros_venv() -> PathBuf {
    match std::env::var_os("ROS_VENV") {
        Some(v) if !v.is_empty() => {
            let v = PathBuf::from(v);
            if v.is_absolute() {
                v
            } else {
                workspace().join(v)
            }
        }
        _ => workspace().join(".venv-ros"),
    }
}

/// The venv's tools the build needs; panics with a clear message if one is missing.
fn check_venv(venv: &Path) {
    for tool in [
        "bin/python",
        "bin/colcon",
        "bin/cargo-ament-build",
        "bin/cmake",
    ] {
        let path = venv.join(tool);
        assert!(
            path.is_file(),
            "the ROS 2 venv is incomplete: no {} (ROS_VENV={}). Create or update it with \
             tools/ros-venv (tools/test does so before the cargo tests; it installs colcon, \
             colcon-ros-cargo and cargo-ament-build pinned in tools/ros-requirements.txt) or \
             point ROS_VENV at one.",
            path.display(),
            venv.display()
        );
    }
}

/// A Rust package of the cargo workspace, as colcon will see it.
#[derive(Debug)]
struct CargoPackage {
    name: String,
    /// `<build_type>` of its package.xml, if it has one.
    build_type: Option<String>,
    colcon_ignored: bool,
    has_ros_feature: bool,
    /// Binary targets with their required features.
    bins: Vec<(String, Vec<String>)>,
}

fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

fn workspace_packages() -> Vec<CargoPackage> {
    let out = Command::new(cargo())
        .current_dir(workspace())
        .args([
            "metadata",
            "--no-deps",
            "--format-version",
            "1",
            "--offline",
            "--locked",
        ])
        .output()
        .expect("run cargo metadata");
    assert!(
        out.status.success(),
        "cargo metadata failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: Value = serde_json::from_slice(&out.stdout).expect("cargo metadata JSON");
    meta["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .map(|p| {
            let dir = Path::new(p["manifest_path"].as_str().expect("manifest_path"))
                .parent()
                .expect("package dir")
                .to_path_buf();
            let build_type = fs::read_to_string(dir.join("package.xml")).ok().map(|xml| {
                let start = xml
                    .find("<build_type>")
                    .unwrap_or_else(|| panic!("no <build_type> in {}", dir.display()))
                    + "<build_type>".len();
                let end = start + xml[start..].find("</build_type>").expect("</build_type>");
                xml[start..end].trim().to_string()
            });
            let bins = p["targets"]
                .as_array()
                .expect("targets")
                .iter()
                .filter(|t| {
                    t["kind"]
                        .as_array()
                        .is_some_and(|k| k.contains(&json!("bin")))
                })
                .map(|t| {
                    let features = t["required-features"]
                        .as_array()
                        .map(|f| {
                            f.iter()
                                .map(|f| f.as_str().expect("feature").to_string())
                                .collect()
                        })
                        .unwrap_or_default();
                    (
                        t["name"].as_str().expect("target name").to_string(),
                        features,
                    )
                })
                .collect();
            CargoPackage {
                name: p["name"].as_str().expect("name").to_string(),
                colcon_ignored: dir.join("COLCON_IGNORE").exists(),
                has_ros_feature: p["features"].get(ROS_FEATURE).is_some(),
                build_type,
                bins,
            }
        })
        .collect()
}

/// Runs `cmd` to completion with a time limit, collecting its output (read while it runs, so
/// a full pipe cannot stall it); panics on timeout.
fn output_within(cmd: &mut Command, limit: Duration, what: &str) -> Output {
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("start {what}: {e}"));
    fn collect(mut pipe: impl Read + Send + 'static) -> thread::JoinHandle<Vec<u8>> {
        thread::spawn(move || {
            let mut buf = Vec::new();
            let _ = pipe.read_to_end(&mut buf);
            buf
        })
    }
    let stdout = collect(child.stdout.take().expect("stdout"));
    let stderr = collect(child.stderr.take().expect("stderr"));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            // Not joining the readers: a surviving grandchild may hold the pipes open.
            panic!("{what} did not finish within {limit:?}");
        }
        thread::sleep(Duration::from_millis(50));
    };
    Output {
        status,
        stdout: stdout.join().expect("stdout reader"),
        stderr: stderr.join().expect("stderr reader"),
    }
}

/// The last `n` lines of a colcon output, without the very long lines (colcon-cargo echoes
/// `cargo metadata` JSON), each cut to a readable length.
fn tail(bytes: &[u8], n: usize) -> String {
    let text = String::from_utf8_lossy(bytes);
    let lines: Vec<String> = text
        .lines()
        .filter(|l| l.len() < 4000)
        .map(|l| l.chars().take(400).collect())
        .collect();
    lines[lines.len().saturating_sub(n)..].join("\n")
}

/// colcon's one-line results per package (`Finished <<< pkg [..]`, `Failed <<< ...`) and its
/// summary, from its standard output.
fn package_results(stdout: &[u8]) -> String {
    String::from_utf8_lossy(stdout)
        .lines()
        .filter(|l| {
            ["Starting", "Finished", "Failed", "Aborted", "Summary", "  "]
                .iter()
                .any(|p| l.starts_with(p))
                && l.len() < 400
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// What the build must leave as it was in the source tree.
fn source_tree_state(root: &Path) -> BTreeMap<&'static str, Option<Vec<u8>>> {
    let mut state = BTreeMap::new();
    state.insert("Cargo.lock", fs::read(root.join("Cargo.lock")).ok());
    state.insert(
        ".cargo/config.toml",
        fs::read(root.join(".cargo/config.toml")).ok(),
    );
    for dir in ["build", "install", "log"] {
        state.insert(dir, root.join(dir).exists().then(Vec::new));
    }
    state
}

#[test]
fn colcon_builds_every_ros_package() {
    let root = workspace();
    let venv = ros_venv();
    check_venv(&venv);

    // The ROS packages as colcon will find them; the internal test crate is not one.
    let packages = workspace_packages();
    let ros_packages: BTreeSet<&str> = packages
        .iter()
        .filter(|p| p.build_type.is_some() && !p.colcon_ignored)
        .map(|p| p.name.as_str())
        .collect();
    assert_eq!(
        ros_packages,
        BTreeSet::from(EXPECTED_PACKAGES),
        "the workspace's ROS packages (package.xml, no COLCON_IGNORE) are not the expected ones"
    );
    let swarm_tests = packages
        .iter()
        .find(|p| p.name == "swarm_tests")
        .expect("swarm_tests in the workspace");
    assert!(
        swarm_tests.colcon_ignored,
        "tests/ needs a COLCON_IGNORE, or colcon builds swarm_tests as a plain cargo package"
    );
    let rust_ros: Vec<&CargoPackage> = packages
        .iter()
        .filter(|p| p.build_type.as_deref() == Some("ament_cargo") && !p.colcon_ignored)
        .collect();

    // Per-package cargo arguments: `--features ros` where the package has that feature.
    let tmp = tempfile::Builder::new()
        .prefix("colcon-build-")
        .tempdir()
        .expect("temporary directory");
    let base = tmp.path();
    let names: serde_json::Map<String, Value> = rust_ros
        .iter()
        .filter(|p| p.has_ros_feature)
        .map(|p| {
            (
                p.name.clone(),
                json!({ "cargo-args": ["--features", ROS_FEATURE] }),
            )
        })
        .collect();
    let meta_file = base.join("colcon.meta");
    fs::write(&meta_file, json!({ "names": names }).to_string()).expect("write colcon.meta");

    let (build, install, log) = (base.join("build"), base.join("install"), base.join("log"));
    let cargo_build_dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("colcon-cargo-build");
    let path = std::env::join_paths(std::iter::once(venv.join("bin")).chain(
        std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()),
    ))
    .expect("PATH");

    let before = source_tree_state(&root);
    let mut colcon = Command::new(venv.join("bin/colcon"));
    colcon
        // colcon-ros-cargo writes .cargo/config.toml into colcon's working directory.
        .current_dir(base)
        .env("PATH", &path)
        .env("AMENT_PREFIX_PATH", &venv)
        .env("CMAKE_PREFIX_PATH", &venv)
        .env("COLCON_HOME", base.join("colcon-home"))
        .env("PYTHONNOUSERSITE", "1")
        .env("CARGO_BUILD_BUILD_DIR", &cargo_build_dir)
        // Debug info is of no use here and makes the build slower and the build dir larger.
        .env("CARGO_PROFILE_DEV_DEBUG", "false")
        .env_remove("PYTHONPATH")
        .env_remove("COLCON_PREFIX_PATH")
        .env_remove("COLCON_DEFAULTS_FILE")
        .arg("--log-base")
        .arg(&log)
        .arg("build")
        .arg("--base-paths")
        .arg(&root)
        .arg("--build-base")
        .arg(&build)
        .arg("--install-base")
        .arg(&install)
        .arg("--metas")
        .arg(&meta_file)
        .arg("--cmake-args")
        .arg("-DBUILD_TESTING=OFF")
        .arg(format!(
            "-DPython3_EXECUTABLE={}",
            venv.join("bin/python").display()
        ))
        // The installed programs only answer `--help` here: build the dependencies
        // without optimisation, which compiles faster (the workspace's dev profile
        // optimises them for the simulations the tests run; BENCHMARKS.md has the times).
        .args([
            "--cargo-args",
            "--locked",
            "--offline",
            "--config",
            "profile.dev.package.\"*\".opt-level=0",
        ]);
    let start = Instant::now();
    let out = output_within(&mut colcon, Duration::from_secs(3600), "colcon build");
    eprintln!(
        "colcon build of {} packages: {:.1} s (cargo build dir {})\n{}",
        EXPECTED_PACKAGES.len(),
        start.elapsed().as_secs_f64(),
        cargo_build_dir.display(),
        package_results(&out.stdout)
    );
    assert!(
        out.status.success(),
        "colcon build failed ({}): {:?}\n--- colcon's package results ---\n{}\n--- stderr (tail) \
         ---\n{}",
        out.status,
        colcon,
        package_results(&out.stdout),
        tail(&out.stderr, 80)
    );
    assert_eq!(
        source_tree_state(&root),
        before,
        "colcon build changed the source tree (Cargo.lock, .cargo/config.toml, build/, install/ \
         or log/ at {})",
        root.display()
    );

    // Exactly the expected packages, each registered in the ament index.
    let installed: BTreeSet<String> = fs::read_dir(&install)
        .expect("install base")
        .map(|e| e.expect("entry"))
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        installed,
        EXPECTED_PACKAGES.iter().map(|s| s.to_string()).collect(),
        "packages in the install tree {}",
        install.display()
    );
    for pkg in EXPECTED_PACKAGES {
        let prefix = install.join(pkg);
        for file in [
            format!("share/ament_index/resource_index/packages/{pkg}"),
            format!("share/{pkg}/package.xml"),
        ] {
            assert!(
                prefix.join(&file).is_file(),
                "{pkg}: no {file} in the install tree"
            );
        }
    }
    assert!(install.join("setup.sh").is_file(), "no install/setup.sh");
    for dir in ["launch", "config", "rviz"] {
        assert!(
            install
                .join("launch_scripts/share/launch_scripts")
                .join(dir)
                .is_dir(),
            "launch_scripts: no share/launch_scripts/{dir} ([package.metadata.ros] install_to_share)"
        );
    }
    for file in [
        "launch/swarm.launch.py",
        "launch/real_robots.launch.py",
        "config/search_params.yaml",
        "rviz/swarm.rviz",
    ] {
        assert!(
            install
                .join("launch_scripts/share/launch_scripts")
                .join(file)
                .is_file(),
            "launch_scripts: {file} not installed"
        );
    }

    // Every executable of every Rust ROS package, with the features it was built with.
    let mut executables: BTreeSet<(String, String)> = BTreeSet::new();
    for pkg in &rust_ros {
        let features: BTreeSet<&str> = if pkg.has_ros_feature {
            BTreeSet::from([ROS_FEATURE])
        } else {
            BTreeSet::new()
        };
        for (bin, required) in &pkg.bins {
            assert!(
                required.iter().all(|f| features.contains(f.as_str())),
                "{}: binary {bin} needs features {required:?}, colcon builds it with {features:?}",
                pkg.name
            );
            executables.insert((pkg.name.clone(), bin.clone()));
        }
    }
    for (pkg, bin) in REQUIRED_EXECUTABLES {
        assert!(
            executables.contains(&(pkg.to_string(), bin.to_string())),
            "cargo metadata lists no binary {bin} in {pkg}"
        );
    }
    for (pkg, bin) in &executables {
        let exe = install.join(pkg).join("lib").join(pkg).join(bin);
        let mode = fs::metadata(&exe)
            .unwrap_or_else(|e| panic!("{pkg}: {bin} is not installed at {}: {e}", exe.display()))
            .permissions()
            .mode();
        assert!(
            exe.is_file() && mode & 0o111 != 0,
            "{} is not an executable file (mode {mode:o})",
            exe.display()
        );
        let out = output_within(
            Command::new(&exe).arg("--help"),
            Duration::from_secs(60),
            &format!("{} --help", exe.display()),
        );
        assert!(
            out.status.success() && !out.stdout.is_empty(),
            "{} --help: {}\n{}{}",
            exe.display(),
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }

    // The interface package's Python module, with the venv's rclpy, from this install tree.
    let mut messages: Vec<String> = fs::read_dir(root.join("interfaces/msg"))
        .expect("interfaces/msg")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "msg"))
        .map(|p| p.file_stem().expect("stem").to_string_lossy().into_owned())
        .collect();
    messages.sort();
    assert!(!messages.is_empty(), "no interfaces/msg/*.msg");
    let script = r#"
import sys
import rclpy, rclpy.serialization
import epuck_interfaces.msg as m
install, names = sys.argv[1], sys.argv[2:]
assert m.__file__.startswith(install + "/"), f"epuck_interfaces.msg from {m.__file__}, not {install}"
for name in names:
    data = rclpy.serialization.serialize_message(getattr(m, name)())
    assert type(rclpy.serialization.deserialize_message(data, getattr(m, name))).__name__ == name
print(m.__file__)
"#;
    let out = output_within(
        Command::new("sh")
            .arg("-c")
            .arg(r#". "$1/setup.sh" && shift && exec "$@""#)
            .arg("sh")
            .arg(&install)
            .arg(venv.join("bin/python"))
            .arg("-c")
            .arg(script)
            .arg(&install)
            .args(&messages)
            .env("PATH", &path)
            .env("AMENT_PREFIX_PATH", &venv)
            .env("PYTHONNOUSERSITE", "1")
            .env_remove("PYTHONPATH")
            .env_remove("COLCON_PREFIX_PATH"),
        Duration::from_secs(120),
        "python import of epuck_interfaces.msg",
    );
    assert!(
        out.status.success(),
        "epuck_interfaces.msg does not import and serialise {messages:?} with {} after sourcing \
         {}/setup.sh: {}\n{}{}",
        venv.join("bin/python").display(),
        install.display(),
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
