//! CDR encoding of messages. With the encapsulation header (`00 01 00 00`:
//! CDR little-endian, no options) as rosbag2 stores them in MCAP and as a
//! DDS sample's serialized payload; both byte orders are read back.

use crate::schema::Message;
use crate::MsgError;
use byteorder::{BigEndian, LittleEndian};

/// The encapsulation header of little-endian plain CDR.
pub const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// The CDR body (no header), little-endian.
pub fn encode_body<M: Message>(msg: &M) -> Result<Vec<u8>, MsgError> {
    cdr_encoding::to_vec::<M, LittleEndian>(msg).map_err(|e| MsgError::Cdr { type_name: M::SCHEMA.name, reason: e.to_string() })
}

/// Header + body, little-endian: what rosbag2 stores and DDS sends.
pub fn encode<M: Message>(msg: &M) -> Result<Vec<u8>, MsgError> {
    let body = encode_body(msg)?;
    let mut out = Vec::with_capacity(body.len() + 4);
    out.extend_from_slice(&CDR_LE);
    out.extend_from_slice(&body);
    Ok(out)
}

/// Decodes header + body, either byte order.
pub fn decode<M: Message>(data: &[u8]) -> Result<M, MsgError> {
    if data.len() < 4 {
        return Err(MsgError::TooShort(data.len()));
    }
    let body = &data[4..];
    let err = |e: cdr_encoding::Error| MsgError::Cdr { type_name: M::SCHEMA.name, reason: e.to_string() };
    match (data[0], data[1]) {
        (0x00, 0x01) => cdr_encoding::from_bytes::<M, LittleEndian>(body).map(|(m, _)| m).map_err(err),
        (0x00, 0x00) => cdr_encoding::from_bytes::<M, BigEndian>(body).map(|(m, _)| m).map_err(err),
        (a, b) => Err(MsgError::Encapsulation(a, b)),
    }
}

/// Decodes a little-endian body without header.
pub fn decode_body<M: Message>(body: &[u8]) -> Result<M, MsgError> {
    cdr_encoding::from_bytes::<M, LittleEndian>(body)
        .map(|(m, _)| m)
        .map_err(|e| MsgError::Cdr { type_name: M::SCHEMA.name, reason: e.to_string() })
}
