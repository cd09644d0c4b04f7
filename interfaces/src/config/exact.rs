//! Fixed-length lists in the configuration, read exactly: serde's own `[T; N]` reads the
//! first N elements and leaves the rest to the format, and the `toml` crate drops them, so
//! `step_size_m = [0.1, 0.5, 1.0]` became `[0.1, 0.5]` without a word. These read the whole
//! list and refuse any other length, saying which length was expected (the format's error
//! names the key and its line).

use serde::de::{Deserialize, Deserializer, Error};

/// A list of exactly `N` numbers.
pub fn array<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    exactly(v)
}

/// A list of rows of exactly `N` numbers each (any number of rows).
pub fn rows<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<Vec<[f64; N]>, D::Error> {
    Vec::<Vec<f64>>::deserialize(d)?
        .into_iter()
        .map(exactly)
        .collect()
}

fn exactly<E: Error, const N: usize>(v: Vec<f64>) -> Result<[f64; N], E> {
    let len = v.len();
    v.try_into()
        .map_err(|_| E::invalid_length(len, &format!("a list of exactly {N} numbers").as_str()))
}

#[cfg(test)]
mod tests {
    #[derive(Debug, serde::Deserialize)]
    struct T {
        #[serde(deserialize_with = "super::array")]
        pair: [f64; 2],
        #[serde(default, deserialize_with = "super::rows")]
        rows: Vec<[f64; 3]>,
    }

    #[test]
    fn longer_and_shorter_lists_are_refused_with_the_expected_length() {
        let t: T = toml::from_str("pair = [1.0, 2.0]\nrows = [[1, 2, 3]]\n").unwrap();
        assert_eq!((t.pair, t.rows), ([1.0, 2.0], vec![[1.0, 2.0, 3.0]]));
        for (text, got) in [
            ("pair = [1.0, 2.0, 3.0]\n", "3"),
            ("pair = [1.0]\n", "1"),
            ("pair = [1.0, 2.0]\nrows = [[1, 2, 3], [4, 5, 6, 7]]\n", "4"),
        ] {
            let e = toml::from_str::<T>(text).unwrap_err().to_string();
            assert!(e.contains(&format!("invalid length {got}")), "{e}");
            assert!(e.contains("exactly"), "{e}");
            let key = if text.contains("7]") { "rows" } else { "pair" };
            assert!(e.contains(key), "{e}");
        }
    }
}
