//! A message's bytes as a ros2-client publisher puts them on the wire (rustdds's
//! `CDRSerializerAdapter` with little-endian byte order): the encapsulation header
//! `00 01 00 00` (CDR, little-endian, no options), then the CDR body from the same
//! `cdr-encoding` serializer. So a bag written without DDS holds exactly the bytes a DDS
//! recorder receives (a test compares the two: `launch_scripts/tests/record.rs`).

use serde::Serialize;

use super::BagError;

/// The encapsulation header of a little-endian CDR payload.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// `value` as wire bytes, appended to `out` (cleared first), so a caller can reuse one
/// buffer for every message.
pub fn serialize_into<T: Serialize>(value: &T, out: &mut Vec<u8>) -> Result<(), BagError> {
    out.clear();
    out.extend_from_slice(&CDR_LE_HEADER);
    // CDR aligns every primitive to its size from the start of the body, so the body is
    // serialized on its own and appended.
    let body = cdr_encoding::to_vec::<T, byteorder::LittleEndian>(value)
        .map_err(|e| BagError::Schema(format!("CDR serialisation: {e}")))?;
    out.extend_from_slice(&body);
    Ok(())
}

/// `value` as wire bytes.
pub fn serialize<T: Serialize>(value: &T) -> Result<Vec<u8>, BagError> {
    let mut out = Vec::new();
    serialize_into(value, &mut out)?;
    Ok(out)
}
