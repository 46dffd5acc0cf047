//! CDR payloads as ROS 2 puts them on the wire and in MCAP `cdr` channels: a 4-byte
//! encapsulation header (`00 01 00 00` = plain CDR, little-endian) and the serde encoding.

use byteorder::{BigEndian, LittleEndian};
use serde::{Serialize, de::DeserializeOwned};

/// A message that could not be encoded or decoded, and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("CDR: {0}")]
pub struct CdrError(pub String);

/// Encapsulation header of little-endian plain CDR.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Serialises a message into a little-endian CDR payload with its header.
pub fn encode<T: Serialize>(msg: &T) -> Result<Vec<u8>, CdrError> {
    let mut out = Vec::with_capacity(256);
    encode_into(msg, &mut out)?;
    Ok(out)
}

/// [`encode`] into `out` (cleared first), reusing its allocation: a recorder writing
/// camera frames would otherwise grow a fresh megabyte buffer by doubling per message.
pub fn encode_into<T: Serialize>(msg: &T, out: &mut Vec<u8>) -> Result<(), CdrError> {
    out.clear();
    out.extend_from_slice(&CDR_LE_HEADER);
    cdr_encoding::to_writer::<T, LittleEndian, _>(&mut *out, msg)
        .map_err(|e| CdrError(e.to_string()))
}

/// Deserialises a CDR payload (either byte order, as the header says).
pub fn decode<T: DeserializeOwned>(payload: &[u8]) -> Result<T, CdrError> {
    if payload.len() < 4 {
        return Err(CdrError(format!(
            "payload of {} bytes is shorter than the 4-byte CDR header",
            payload.len()
        )));
    }
    let body = &payload[4..];
    let result = match payload[1] {
        0x01 | 0x03 => cdr_encoding::from_bytes::<T, LittleEndian>(body),
        0x00 | 0x02 => cdr_encoding::from_bytes::<T, BigEndian>(body),
        other => {
            return Err(CdrError(format!(
                "unsupported CDR encapsulation 0x{:02x}{other:02x}",
                payload[0]
            )));
        }
    };
    result.map(|(v, _)| v).map_err(|e| CdrError(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::*;

    #[test]
    fn twist_bytes_are_plain_cdr() {
        let b = encode(&Twist::planar(0.5, -0.25)).unwrap();
        assert_eq!(&b[..4], &CDR_LE_HEADER);
        assert_eq!(b.len(), 4 + 6 * 8);
        assert_eq!(&b[4..12], &0.5f64.to_le_bytes());
        assert_eq!(&b[44..52], &(-0.25f64).to_le_bytes());
    }

    #[test]
    fn header_string_is_padded_and_terminated() {
        // sec, nanosec, then string length (incl. NUL) and bytes, as rclcpp writes them.
        let h = Header {
            stamp: Time { sec: 7, nanosec: 9 },
            frame_id: "map".into(),
        };
        let b = encode(&h).unwrap();
        assert_eq!(
            &b[4..],
            &[7, 0, 0, 0, 9, 0, 0, 0, 4, 0, 0, 0, b'm', b'a', b'p', 0]
        );
    }

    #[test]
    fn image_round_trip_and_truncation_is_an_error() {
        let img = Image {
            header: Header::default(),
            height: 2,
            width: 3,
            encoding: "rgb8".into(),
            is_bigendian: 0,
            step: 9,
            data: (0..18).collect(),
        };
        let b = encode(&img).unwrap();
        assert_eq!(decode::<Image>(&b).unwrap(), img);
        assert!(decode::<Image>(&b[..b.len() - 3]).is_err());
        assert!(decode::<Image>(&b[..2]).is_err());
    }

    #[test]
    fn odometry_round_trip() {
        let mut o = Odometry::default();
        o.pose.pose.position.x = 1.5;
        o.pose.covariance[35] = 0.1;
        o.child_frame_id = "base_link".into();
        assert_eq!(decode::<Odometry>(&encode(&o).unwrap()).unwrap(), o);
    }
}
