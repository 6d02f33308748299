//! Frames the viewer draws: decoded from telemetry datagrams or taken from a running
//! simulation, and the JSON the page reads.

use serde_json::json;

pub use telemetry::Rejected;

/// A frame the page draws: the telemetry frame, plus, when the viewer runs the whole
/// system itself, the reference and every vehicle's pose of a system of several (x, y, z,
/// phi, theta, psi, in the order of `Hub::set_scene`'s vehicles).
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub pose: telemetry::Frame,
    pub reference: Option<[f64; 4]>,
    pub vehicles: Vec<[f64; 6]>,
}

/// Decodes one telemetry datagram (the format of the `telemetry` crate).
pub fn decode(datagram: &[u8]) -> Result<Frame, Rejected> {
    let pose = telemetry::Frame::decode(datagram)?;
    Ok(Frame {
        pose,
        reference: None,
        vehicles: Vec::new(),
    })
}

impl Frame {
    pub fn to_json(&self) -> String {
        let p = &self.pose;
        // Thrust and battery always: zeros are "not given" to the page (a QFT1 datagram, a
        // plant without the propulsion model, a battery model that is off).
        let mut v = json!({
            "time": p.time,
            "position": p.position,
            "attitude": p.attitude,
            "omega": p.omega,
            "thrust": p.thrust,
            "battery": p.battery,
        });
        if let Some(r) = self.reference {
            v["reference"] = json!(r);
        }
        if !self.vehicles.is_empty() {
            v["vehicles"] = json!(self.vehicles);
        }
        v.to_string()
    }
}

/// `{"name": [values…], …}`; values that are not finite become null.
pub fn columns_json(columns: &[(String, Vec<f64>)]) -> String {
    let map: serde_json::Map<String, serde_json::Value> = columns
        .iter()
        .map(|(name, values)| (name.clone(), json!(values)))
        .collect();
    serde_json::Value::Object(map).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_the_telemetry_datagrams() {
        let sent = telemetry::Frame {
            time: 1.5,
            position: [1.0, 2.0, 3.0],
            attitude: [0.1, 0.2, 0.3],
            omega: [400.0, 401.0, 402.0, 403.0],
            thrust: [2.5, 2.6, 2.7, 2.8],
            battery: [15.2, 12.5, 0.875],
        };
        let f = decode(&sent.encode()).unwrap();
        assert_eq!(f.pose, sent);
        assert_eq!(f.reference, None);
        let v: serde_json::Value = serde_json::from_str(&f.to_json()).unwrap();
        assert_eq!(v["position"], json!([1.0, 2.0, 3.0]));
        assert_eq!(v["omega"][3], json!(403.0));
        assert_eq!(v["thrust"], json!([2.5, 2.6, 2.7, 2.8]));
        assert_eq!(v["battery"], json!([15.2, 12.5, 0.875]));
        assert!(v.get("reference").is_none());
    }

    /// A QFT1 datagram (an FMU built before QFT2) is a frame with zero thrust and battery.
    #[test]
    fn decodes_the_first_format() {
        let mut d = b"QFT1".to_vec();
        for v in [
            0.5, 1.0, 2.0, 3.0, 0.0, 0.0, 0.1, 400.0, 401.0, 402.0, 403.0,
        ] {
            d.extend_from_slice(&f64::to_le_bytes(v));
        }
        let f = decode(&d).unwrap();
        assert_eq!(f.pose.time, 0.5);
        assert_eq!(f.pose.omega, [400.0, 401.0, 402.0, 403.0]);
        let v: serde_json::Value = serde_json::from_str(&f.to_json()).unwrap();
        assert_eq!(v["thrust"], json!([0.0, 0.0, 0.0, 0.0]));
        assert_eq!(v["battery"], json!([0.0, 0.0, 0.0]));
    }

    #[test]
    fn rejects_what_is_not_a_frame() {
        assert_eq!(decode(b"hello"), Err(Rejected::Malformed));
        assert_eq!(decode(&[0u8; 1500]), Err(Rejected::Oversized));
    }

    #[test]
    fn non_finite_values_are_null() {
        let text = columns_json(&[("x".into(), vec![1.0, f64::NAN])]);
        assert_eq!(text, r#"{"x":[1.0,null]}"#);
    }
}
