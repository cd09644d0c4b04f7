//! Which code made an output: every file of `swarm` that records a configuration
//! (`summary.json`, `config.toml`, `launch.json`, a grid's `grid.json`, a study's
//! `sensitivity-spec.json`, a landscape's `landscape-spec.json` and `landscape.json`, a
//! bag's `metadata.yaml`) also records the program's name and version, its git commit and
//! whether the tree had uncommitted changes, so a result can be traced to the code that
//! produced it. The commit is read when the binary is built (`build.rs`); outside a git
//! checkout it is "unknown".
//!
//! In stored specifications that a resumed run compares with its own (`grid.json`,
//! `landscape-spec.json`), the record sits beside the specification, not in it: a grid
//! started by one commit can be finished by the next.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use epuck_interfaces::config::ExperimentConfig;

/// The key under which the record is stored, in JSON objects and in bags' `custom_data`.
pub const TOOL_KEY: &str = "tool";

/// The program that wrote a file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tool {
    /// `swarm`.
    pub name: String,
    /// The crate's version (the workspace's).
    pub version: String,
    /// The full hash of the commit the binary was built from, or "unknown".
    pub commit: String,
    /// Tracked files differed from the commit when the binary was built; `None` (null)
    /// when that is not known (no git checkout).
    pub modified: Option<bool>,
}

impl Tool {
    /// This binary.
    pub fn this_build() -> Self {
        Self {
            name: "swarm".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            commit: env!("SWARM_GIT_COMMIT").into(),
            modified: match env!("SWARM_GIT_MODIFIED") {
                "true" => Some(true),
                "false" => Some(false),
                _ => None,
            },
        }
    }

    /// The record as one line of JSON (a bag's `custom_data.tool`).
    pub fn to_json_line(&self) -> String {
        serde_json::to_string(self).expect("a tool record serialises")
    }

    /// The record as a TOML comment line, `# tool = { name = "swarm", ... }`: a TOML file
    /// keeps it and is read back unchanged (`--config` ignores comments); uncommented, it
    /// is the same record in TOML.
    pub fn toml_comment(&self) -> String {
        let modified = self
            .modified
            .map_or("\"unknown\"".to_string(), |m| m.to_string());
        format!(
            "# {TOOL_KEY} = {{ name = \"{}\", version = \"{}\", commit = \"{}\", modified = {modified} }}\n",
            self.name, self.version, self.commit
        )
    }
}

/// A configuration file as a run directory stores it (`config.toml`): the record of this
/// build as a comment line, then the configuration. `--config` reads it back as it reads
/// the configuration alone.
pub fn config_toml(config: &ExperimentConfig) -> String {
    format!("{}{}", Tool::this_build().toml_comment(), config.to_toml())
}

/// `value` as pretty JSON, an object whose first key is `"tool"` (this build) followed by
/// `value`'s own fields; `value` must serialise as a JSON object (a struct).
pub fn json_with_tool<T: Serialize>(value: &T) -> serde_json::Result<Vec<u8>> {
    #[derive(Serialize)]
    struct WithTool<'a, T> {
        tool: Tool,
        #[serde(flatten)]
        value: &'a T,
    }
    serde_json::to_vec_pretty(&WithTool {
        tool: Tool::this_build(),
        value,
    })
}

/// Read what [`json_with_tool`] wrote (or a file written before there was a record): the
/// value, without its `"tool"`, with `T`'s own checks (unknown keys stay errors).
pub fn from_json_with_tool<T: DeserializeOwned>(text: &str) -> serde_json::Result<T> {
    let mut v: serde_json::Value = serde_json::from_str(text)?;
    if let Some(object) = v.as_object_mut() {
        object.remove(TOOL_KEY);
    }
    serde_json::from_value(v)
}

/// A study's description in `dir/file` ([`json_with_tool`]): written with the directory if
/// it is not there yet, otherwise read back and required to equal `spec`, so that a resumed
/// or sharded study cannot mix results of two different ones. `differs` ends the error:
/// "<dir> holds a different {differs}".
pub fn store_or_check_spec<T: Serialize + DeserializeOwned + PartialEq>(
    dir: &std::path::Path,
    file: &str,
    spec: &T,
    kind: &str,
    differs: &str,
) -> anyhow::Result<()> {
    use anyhow::Context;
    let path = dir.join(file);
    if path.exists() {
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        let stored: T = from_json_with_tool(&text)
            .with_context(|| format!("{} is not a {kind} description", path.display()))?;
        if stored != *spec {
            anyhow::bail!("{} holds a different {differs}", dir.display());
        }
        return Ok(());
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    // With the record of the code that started the study, beside (not in) the spec.
    crate::atomic::write_atomic(&path, &json_with_tool(spec)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn this_build_knows_its_commit_in_a_checkout() {
        let t = Tool::this_build();
        assert_eq!(t.name, "swarm");
        assert_eq!(t.version, env!("CARGO_PKG_VERSION"));
        // Built from a git checkout (the tests are), the commit is a full hash; "unknown"
        // only where git could not tell, and then so is `modified`.
        if t.commit == "unknown" {
            assert_eq!(t.modified, None);
        } else {
            assert_eq!(t.commit.len(), 40, "{}", t.commit);
            assert!(t.commit.bytes().all(|b| b.is_ascii_hexdigit()));
            assert!(t.modified.is_some());
        }
        let back: Tool = serde_json::from_str(&t.to_json_line()).unwrap();
        assert_eq!(back, t);
    }

    #[test]
    fn a_config_toml_with_its_record_reads_back_as_the_configuration() {
        let c = ExperimentConfig {
            seed: 17,
            ..ExperimentConfig::default()
        };
        let text = config_toml(&c);
        assert!(text.starts_with("# tool = { name = \"swarm\""), "{text}");
        assert_eq!(ExperimentConfig::from_toml(&text).unwrap(), c);
        // Uncommented, the line is the record in TOML.
        let line = text.lines().next().unwrap().trim_start_matches("# ");
        let table: toml::Table = line.parse().unwrap();
        let tool = Tool::this_build();
        assert_eq!(table["tool"]["commit"].as_str(), Some(tool.commit.as_str()));
        assert_eq!(
            table["tool"]["version"].as_str(),
            Some(tool.version.as_str())
        );
    }

    #[test]
    fn json_with_tool_puts_the_record_first_and_reads_back_without_it() {
        #[derive(Debug, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Spec {
            runs: usize,
            base: ExperimentConfig,
        }
        let spec = Spec {
            runs: 3,
            base: ExperimentConfig::default(),
        };
        let bytes = json_with_tool(&spec).unwrap();
        let text = String::from_utf8(bytes).unwrap();
        assert!(
            text.starts_with("{\n  \"tool\": {\n    \"name\": \"swarm\""),
            "{text}"
        );
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["runs"], 3);
        assert_eq!(from_json_with_tool::<Spec>(&text).unwrap(), spec);
        // Files written before the record, and the record's absence, read the same.
        let old = serde_json::to_string_pretty(&spec).unwrap();
        assert_eq!(from_json_with_tool::<Spec>(&old).unwrap(), spec);
        // Unknown keys are still errors.
        let extra = text.replacen("\"runs\"", "\"colour\": 1, \"runs\"", 1);
        assert!(from_json_with_tool::<Spec>(&extra).is_err());
    }
}
