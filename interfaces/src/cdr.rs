//! A message's bytes as a ros2-client publisher puts them on the wire (rustdds's
//! `CDRSerializerAdapter` with little-endian byte order): the encapsulation header
//! `00 01 00 00` (CDR, little-endian, no options), then the CDR body from the same
//! `cdr-encoding` serializer. So a bag written without DDS holds exactly the bytes a DDS
//! recorder receives (`tests/tests/ros_serialisation.rs` compares the two serializers for
//! every message type).

use serde::Serialize;

/// A message that could not be turned into CDR, or CDR that is not a message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("CDR: {0}")]
pub struct CdrError(String);

/// The encapsulation header of a little-endian CDR payload.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// `value` as wire bytes, appended to `out` (cleared first), so a caller can reuse one
/// buffer for every message.
pub fn serialize_into<T: Serialize>(value: &T, out: &mut Vec<u8>) -> Result<(), CdrError> {
    out.clear();
    out.extend_from_slice(&CDR_LE_HEADER);
    // CDR aligns every primitive to its size from the start of the body, so the body is
    // serialized on its own and appended.
    let body = cdr_encoding::to_vec::<T, byteorder::LittleEndian>(value)
        .map_err(|e| CdrError(format!("serialisation: {e}")))?;
    out.extend_from_slice(&body);
    Ok(())
}

/// A message from wire bytes (either byte order, as the encapsulation header says).
pub fn deserialize<T: serde::de::DeserializeOwned>(wire: &[u8]) -> Result<T, CdrError> {
    let (header, body) = wire
        .split_at_checked(4)
        .ok_or_else(|| CdrError("a payload shorter than its 4-byte header".into()))?;
    let decoded = match [header[0], header[1]] {
        [0x00, 0x01] => cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(body),
        [0x00, 0x00] => cdr_encoding::from_bytes::<T, byteorder::BigEndian>(body),
        other => {
            return Err(CdrError(format!(
                "encapsulation {other:02x?} is not plain CDR"
            )));
        }
    };
    decoded
        .map(|(value, _)| value)
        .map_err(|e| CdrError(e.to_string()))
}

/// `value` as wire bytes.
pub fn serialize<T: Serialize>(value: &T) -> Result<Vec<u8>, CdrError> {
    let mut out = Vec::new();
    serialize_into(value, &mut out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::epuck::SearchActivity;
    use crate::msg::std_msgs::Header;

    #[test]
    fn round_trip_and_refusals() {
        let m = SearchActivity {
            header: Header::default(),
            phase: SearchActivity::TURNING,
            following: true,
            followed_robot_id: 3,
        };
        let wire = serialize(&m).unwrap();
        assert_eq!(wire[..4], CDR_LE_HEADER);
        assert_eq!(deserialize::<SearchActivity>(&wire).unwrap(), m);
        assert!(deserialize::<SearchActivity>(&wire[..3]).is_err());
        assert!(deserialize::<SearchActivity>(&wire[..wire.len() - 5]).is_err());
        let mut odd = wire.clone();
        odd[1] = 0x07;
        assert!(deserialize::<SearchActivity>(&odd).is_err());
    }
}
