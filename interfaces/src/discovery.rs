//! How far our DDS participants look for peers, from ROS 2 Jazzy's environment variables
//! (`ROS_AUTOMATIC_DISCOVERY_RANGE`, `ROS_STATIC_PEERS` and the deprecated
//! `ROS_LOCALHOST_ONLY`), applied by [`crate::dds::new_context`], which makes every
//! participant of ours. Pure: the caller passes the variables' values.
//!
//! What rustdds 0.15.1 can do (`third_party/rustdds/src/dds/participant.rs`,
//! `DomainParticipantBuilder`): `with_only_networks(addresses)` limits the interfaces it joins
//! the discovery multicast group on, sends multicast from and advertises as its locators;
//! `same_host_loopback` (on by default) also announces the participant to the well-known
//! discovery ports on 127.0.0.1. It has no initial-peers list and no way to stop
//! announcing itself or answering a participant that reaches its discovery port. Hence:
//!
//! | value | Jazzy | here |
//! | --- | --- | --- |
//! | unset, empty, `SUBNET` | multicast discovery on the subnet (Jazzy's default) | rustdds's default: multicast on every interface |
//! | `SYSTEM_DEFAULT` | the middleware's own settings | rustdds's default (the same) |
//! | `LOCALHOST` | discovery with peers on this host only | multicast and advertised locators on the loopback only (`with_only_networks(127.0.0.1)`), announcements to 127.0.0.1's discovery ports |
//! | `OFF` | no discovery, even on this host | refused: other rustdds participants on the host announce themselves to our discovery port, and we would answer |
//! | `ROS_STATIC_PEERS` set | also discover the peers listed | refused: no initial peers in rustdds 0.15.1 |
//! | `ROS_LOCALHOST_ONLY=1` | `LOCALHOST`, the other two ignored (rcl warns) | the same, with the same notes |
//!
//! A remote host that lists one of our `LOCALHOST` nodes in its own `ROS_STATIC_PEERS` is
//! answered by a Jazzy node but cannot reach ours (we advertise only 127.0.0.1): stricter
//! than Jazzy, never wider. Multicast that reaches this host on another interface, joined
//! there by another participant, is still delivered to a `LOCALHOST` participant's
//! multicast socket (Linux's `IP_MULTICAST_ALL`), but its announcements go to the loopback
//! only, so no remote peer learns of it and none is answered: the test
//! `epuck_search/tests/discovery_range.rs` runs a default node beside a `LOCALHOST` one on
//! a host with a second, multicast-capable link and checks that a peer behind that link
//! sees the first and never the second.

/// The discovery range our participants can honour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Range {
    /// Multicast discovery on every interface (Jazzy's `SUBNET`, the default).
    Subnet,
    /// Peers on this host only (Jazzy's `LOCALHOST`).
    Localhost,
}

/// The range the variables ask for, and notes to print (deprecations, ignored variables),
/// as rcl prints them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Discovery {
    pub range: Range,
    pub notes: Vec<String>,
}

/// Jazzy's rules for `ROS_AUTOMATIC_DISCOVERY_RANGE`, `ROS_LOCALHOST_ONLY` and
/// `ROS_STATIC_PEERS` (values as given; `None` = unset). A value we cannot honour, or
/// that rcl does not define, is an error naming the variable and the value.
///
/// When both are set, `ROS_LOCALHOST_ONLY=1` wins and the other two are ignored: rcl's
/// `rcl_init` (`rcl/src/rcl/init.c`, Jazzy) sets the range to LOCALHOST and the static
/// peers to none when localhost_only is enabled, warning "'localhost_only' is enabled,
/// 'automatic_discovery_range' and 'static_peers' will be ignored."; the Jazzy tutorial
/// "Improved Dynamic Discovery" (docs.ros.org/en/jazzy/Tutorials/Advanced/
/// Improved-Dynamic-Discovery.html) defines the values and SUBNET as the default (rcl's
/// `RCL_DEFAULT_DISCOVERY_RANGE`, SUBNET unless built otherwise).
pub fn resolve(
    automatic_range: Option<&str>,
    localhost_only: Option<&str>,
    static_peers: Option<&str>,
) -> Result<Discovery, String> {
    let mut notes = Vec::new();
    let peers: Vec<&str> = static_peers
        .unwrap_or("")
        .split(';')
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .collect();
    match localhost_only {
        None | Some("") | Some("0") => {}
        Some("1") => {
            notes.push(
                "ROS_LOCALHOST_ONLY is deprecated but still honored (as in Jazzy); use \
                 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST instead"
                    .into(),
            );
            if automatic_range.is_some_and(|r| !r.is_empty()) || !peers.is_empty() {
                notes.push(
                    "ROS_LOCALHOST_ONLY=1: ROS_AUTOMATIC_DISCOVERY_RANGE and ROS_STATIC_PEERS \
                     are ignored, as rcl ignores them"
                        .into(),
                );
            }
            return Ok(Discovery {
                range: Range::Localhost,
                notes,
            });
        }
        Some(other) => {
            return Err(format!(
                "ROS_LOCALHOST_ONLY={other:?}: must be 1 or 0 (rcl reads a value starting \
                 with 1 as 1 and anything else as 0; ours refuses to guess)"
            ));
        }
    }
    let range = match automatic_range.unwrap_or("") {
        "" | "SUBNET" | "SYSTEM_DEFAULT" => Range::Subnet,
        "LOCALHOST" => Range::Localhost,
        "OFF" => {
            return Err(
                "ROS_AUTOMATIC_DISCOVERY_RANGE=OFF cannot be honoured: rustdds 0.15.1 cannot \
                 keep a participant from other processes (other rustdds participants on this \
                 host announce themselves to its discovery port, and it answers them); use \
                 LOCALHOST, or run in a private network namespace (tools/netns-run)"
                    .into(),
            );
        }
        other => {
            return Err(format!(
                "ROS_AUTOMATIC_DISCOVERY_RANGE={other:?} is not one of OFF, LOCALHOST, SUBNET, \
                 SYSTEM_DEFAULT (rcl would warn and assume LOCALHOST)"
            ));
        }
    };
    if !peers.is_empty() {
        return Err(format!(
            "ROS_STATIC_PEERS={:?} cannot be honoured: rustdds 0.15.1 has no list of initial \
             peers to announce itself to; unset it (multicast discovery reaches peers on the \
             same subnet)",
            static_peers.unwrap_or("")
        ));
    }
    Ok(Discovery { range, notes })
}

/// [`resolve`] with this process's environment.
pub fn from_environment() -> Result<Discovery, String> {
    let var = |name| std::env::var(name).ok();
    resolve(
        var("ROS_AUTOMATIC_DISCOVERY_RANGE").as_deref(),
        var("ROS_LOCALHOST_ONLY").as_deref(),
        var("ROS_STATIC_PEERS").as_deref(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn range(r: Option<&str>, l: Option<&str>, p: Option<&str>) -> Result<Range, String> {
        resolve(r, l, p).map(|d| d.range)
    }

    #[test]
    fn jazzy_values_and_defaults() {
        assert_eq!(range(None, None, None), Ok(Range::Subnet));
        assert_eq!(range(Some(""), Some(""), Some("")), Ok(Range::Subnet));
        assert_eq!(range(Some("SUBNET"), None, None), Ok(Range::Subnet));
        assert_eq!(range(Some("SYSTEM_DEFAULT"), None, None), Ok(Range::Subnet));
        assert_eq!(range(Some("LOCALHOST"), None, None), Ok(Range::Localhost));
        assert_eq!(
            range(Some("LOCALHOST"), Some("0"), Some(" ; ")),
            Ok(Range::Localhost)
        );
        assert!(resolve(None, None, None).unwrap().notes.is_empty());
    }

    #[test]
    fn localhost_only_is_the_deprecated_localhost_and_wins() {
        let d = resolve(None, Some("1"), None).unwrap();
        assert_eq!(d.range, Range::Localhost);
        assert_eq!(d.notes.len(), 1);
        assert!(d.notes[0].contains("deprecated"));
        // Both set: Jazzy's rule, the range and the static peers are ignored.
        let d = resolve(Some("SUBNET"), Some("1"), Some("10.0.0.1")).unwrap();
        assert_eq!(d.range, Range::Localhost);
        assert!(d.notes[1].contains("ignored"), "{:?}", d.notes);
        assert_eq!(range(Some("OFF"), Some("1"), None), Ok(Range::Localhost));
    }

    #[test]
    fn what_cannot_be_honoured_is_an_error_naming_variable_and_value() {
        let e = range(Some("OFF"), None, None).unwrap_err();
        assert!(e.contains("ROS_AUTOMATIC_DISCOVERY_RANGE=OFF"), "{e}");
        let e = range(Some("localhost"), None, None).unwrap_err();
        assert!(
            e.contains("ROS_AUTOMATIC_DISCOVERY_RANGE=\"localhost\""),
            "{e}"
        );
        let e = range(None, None, Some("192.168.0.1;remote.com")).unwrap_err();
        assert!(
            e.contains("ROS_STATIC_PEERS=\"192.168.0.1;remote.com\""),
            "{e}"
        );
        let e = range(Some("LOCALHOST"), None, Some("10.0.0.2")).unwrap_err();
        assert!(e.contains("ROS_STATIC_PEERS"), "{e}");
        let e = range(None, Some("true"), None).unwrap_err();
        assert!(e.contains("ROS_LOCALHOST_ONLY=\"true\""), "{e}");
    }
}
