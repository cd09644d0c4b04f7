//! ROS 2 names and environment shared by every node: robot namespaces and `ROS_DOMAIN_ID`.

/// The robots' namespace prefix unless a user names another: robot `i` is `/epuck_<i>`.
pub const DEFAULT_PREFIX: &str = "epuck";

/// `/swarm/unresponsive_robots` (`epuck_interfaces/UnresponsiveRobots`): written by the
/// simulator whenever the set of robots it no longer waits for changes, read by the PSO
/// adapters (which stop waiting for those neighbours) and by the launcher.
pub const UNRESPONSIVE_TOPIC: (&str, &str) = ("/swarm", "unresponsive_robots");

/// The namespace prefix with exactly one leading `/`, checked against ROS 2 name rules
/// (letters, digits, `_`, `/` between tokens, no `__`, no token starting with a digit), and
/// such that `<prefix>_<i>` is a valid name too.
pub fn normalise_prefix(prefix: &str) -> Result<String, String> {
    let body = prefix.strip_prefix('/').unwrap_or(prefix);
    let ok = !body.is_empty()
        && !body.ends_with('_')
        && !body.contains("__")
        && body.split('/').all(|t| {
            !t.is_empty()
                && t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                && t.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
        });
    if ok {
        Ok(format!("/{body}"))
    } else {
        Err(format!(
            "namespace prefix {prefix:?} is not a valid ROS 2 name (tokens of letters, digits \
             and single underscores, separated by '/', not starting with a digit)"
        ))
    }
}

/// Namespace of robot `i`: `<prefix>_<i>` (prefix as returned by [`normalise_prefix`]).
pub fn robot_namespace(prefix: &str, i: usize) -> String {
    format!("{prefix}_{i}")
}

/// `ROS_DOMAIN_ID` as ROS 2 reads it: unset or empty means 0. rustdds computes ports as
/// 7400 + 250·id, so ids above 232 cannot be used.
pub fn domain_id_from(value: Option<&str>) -> Result<u16, String> {
    let Some(v) = value.map(str::trim).filter(|v| !v.is_empty()) else {
        return Ok(0);
    };
    match v.parse::<u16>() {
        Ok(id) if id <= 232 => Ok(id),
        _ => Err(format!(
            "ROS_DOMAIN_ID must be an integer in 0..=232, got {v:?}"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_and_domains() {
        assert_eq!(normalise_prefix("epuck").unwrap(), "/epuck");
        assert_eq!(normalise_prefix("/lab/epuck").unwrap(), "/lab/epuck");
        for bad in ["", "/", "9lives", "a__b", "a_", "a//b", "a-b"] {
            assert!(normalise_prefix(bad).is_err(), "{bad:?}");
        }
        assert_eq!(robot_namespace("/epuck", 7), "/epuck_7");
        assert_eq!(domain_id_from(None), Ok(0));
        assert_eq!(domain_id_from(Some("")), Ok(0));
        assert_eq!(domain_id_from(Some(" 7 ")), Ok(7));
        assert!(domain_id_from(Some("233")).is_err());
        assert!(domain_id_from(Some("x")).is_err());
    }
}
