//! `builtin_interfaces`: `Time` and `Duration` (`int32 sec`, `uint32 nanosec`).

use serde::{Deserialize, Serialize};

use super::ros_message_type;

const NANOS_PER_SEC: i64 = 1_000_000_000;

macro_rules! sec_nanosec {
    ($ty:ident, $what:literal) => {
        impl $ty {
            /// Zero.
            pub const ZERO: Self = Self { sec: 0, nanosec: 0 };
            /// The largest representable value (`i32::MAX` s + 999 999 999 ns).
            pub const MAX: Self = Self {
                sec: i32::MAX,
                nanosec: 999_999_999,
            };
            /// The smallest representable value (`i32::MIN` s).
            pub const MIN: Self = Self {
                sec: i32::MIN,
                nanosec: 0,
            };

            pub const fn new(sec: i32, nanosec: u32) -> Self {
                Self { sec, nanosec }
            }

            #[doc = concat!("The ", $what, " nearest to `secs` seconds, rounded to the nanosecond;")]
            /// saturating at [`Self::MIN`] / [`Self::MAX`] (also for ±infinity), NaN gives
            /// [`Self::ZERO`]. Negative values have `sec < 0` and `0 <= nanosec < 1e9`, as in ROS
            /// (−1.5 s is `{sec: −2, nanosec: 500 000 000}`).
            pub fn from_secs_f64(secs: f64) -> Self {
                if secs.is_nan() {
                    return Self::ZERO;
                }
                if secs >= i32::MAX as f64 + 1.0 {
                    return Self::MAX;
                }
                if secs < i32::MIN as f64 {
                    return Self::MIN;
                }
                let whole = secs.floor();
                // Exact: `secs - floor(secs)` is representable for every finite f64.
                let nanos = ((secs - whole) * 1e9).round() as i64;
                Self::from_nanos(whole as i64 * NANOS_PER_SEC + nanos)
            }

            /// Seconds as `f64` (`sec + nanosec·1e-9`; exact to the nanosecond for values up
            /// to about 10⁷ s).
            pub fn as_secs_f64(&self) -> f64 {
                self.sec as f64 + self.nanosec as f64 * 1e-9
            }

            #[doc = concat!("The ", $what, " of `nanos` nanoseconds, saturating.")]
            pub fn from_nanos(nanos: i64) -> Self {
                let sec = nanos.div_euclid(NANOS_PER_SEC);
                if sec > i32::MAX as i64 {
                    return Self::MAX;
                }
                if sec < i32::MIN as i64 {
                    return Self::MIN;
                }
                Self {
                    sec: sec as i32,
                    nanosec: nanos.rem_euclid(NANOS_PER_SEC) as u32,
                }
            }

            /// Total nanoseconds. Never overflows, also for a received value whose `nanosec`
            /// is not below 10⁹ (which ROS forbids but a peer may send).
            pub fn as_nanos(&self) -> i64 {
                self.sec as i64 * NANOS_PER_SEC + self.nanosec as i64
            }
        }
    };
}

/// `builtin_interfaces/Time`: a point in time (ROS time, or sim time from `/clock`).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
)]
pub struct Time {
    /// Seconds since the epoch (sim time: since the simulation started).
    pub sec: i32,
    /// Nanoseconds within the second, `0..1_000_000_000`.
    pub nanosec: u32,
}

/// `builtin_interfaces/Duration`: a span of time (e.g. a marker's lifetime; zero = forever).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
)]
pub struct Duration {
    /// Whole seconds (negative for negative durations).
    pub sec: i32,
    /// Nanoseconds added to `sec`, `0..1_000_000_000`.
    pub nanosec: u32,
}

sec_nanosec!(Time, "time");
sec_nanosec!(Duration, "duration");

ros_message_type!(Time => "builtin_interfaces", Duration => "builtin_interfaces");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_secs_rounds_to_the_nanosecond() {
        assert_eq!(Time::from_secs_f64(0.0), Time::ZERO);
        assert_eq!(Time::from_secs_f64(1.5), Time::new(1, 500_000_000));
        assert_eq!(Time::from_secs_f64(120.064), Time::new(120, 64_000_000));
        assert_eq!(Time::from_secs_f64(2.9999999999), Time::new(3, 0));
        assert_eq!(Time::from_secs_f64(-1.5), Time::new(-2, 500_000_000));
        assert_eq!(Time::from_secs_f64(-0.25).as_secs_f64(), -0.25);
        assert_eq!(Duration::from_secs_f64(0.064), Duration::new(0, 64_000_000));
    }

    #[test]
    fn from_secs_saturates_and_maps_nan_to_zero() {
        assert_eq!(Time::from_secs_f64(f64::NAN), Time::ZERO);
        assert_eq!(Time::from_secs_f64(f64::INFINITY), Time::MAX);
        assert_eq!(Time::from_secs_f64(f64::NEG_INFINITY), Time::MIN);
        assert_eq!(Time::from_secs_f64(1e300), Time::MAX);
        assert_eq!(Time::from_secs_f64(-1e300), Time::MIN);
        assert_eq!(
            Time::from_secs_f64(i32::MAX as f64 + 0.9999999999),
            Time::MAX
        );
        assert_eq!(Time::from_secs_f64(i32::MIN as f64), Time::MIN);
        assert_eq!(Time::from_nanos(i64::MAX), Time::MAX);
        assert_eq!(Time::from_nanos(i64::MIN), Time::MIN);
    }

    #[test]
    fn round_trips() {
        for s in [0.0, 0.001, 1.0, 59.936, 7200.5, 123456.789, -3.25] {
            let t = Time::from_secs_f64(s);
            assert!((t.as_secs_f64() - s).abs() < 1e-9, "{s} -> {t:?}");
            assert!(t.nanosec < 1_000_000_000);
            assert_eq!(Time::from_nanos(t.as_nanos()), t);
        }
        let odd = Time::new(i32::MAX, u32::MAX);
        assert_eq!(
            odd.as_nanos(),
            i32::MAX as i64 * 1_000_000_000 + u32::MAX as i64
        );
        assert!(Time::new(1, 0) < Time::new(1, 1) && Time::new(-1, 5) < Time::ZERO);
    }
}
