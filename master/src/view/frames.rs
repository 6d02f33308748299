//! Frames the viewer draws: decoded from telemetry datagrams or taken from a running
//! simulation, and written as the JSON the page reads.

use quadrotor_plant::telemetry;

pub use quadrotor_plant::telemetry::Rejected;

/// A frame the page draws: the plant's telemetry frame, plus the reference when the
/// viewer runs the whole system itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub pose: telemetry::Frame,
    pub reference: Option<[f64; 4]>,
}

/// Decodes one telemetry datagram (the format is the plant's, plant/src/telemetry.rs).
pub fn decode(datagram: &[u8]) -> Result<Frame, Rejected> {
    let pose = telemetry::Frame::decode(datagram)?;
    Ok(Frame {
        pose,
        reference: None,
    })
}

pub fn number(out: &mut String, v: f64) {
    if v.is_finite() {
        out.push_str(ryu::Buffer::new().format(v));
    } else {
        out.push_str("null");
    }
}

fn array(out: &mut String, values: &[f64]) {
    out.push('[');
    for (i, &v) in values.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        number(out, v);
    }
    out.push(']');
}

impl Frame {
    pub fn to_json(self) -> String {
        let mut s = String::with_capacity(200);
        s.push_str("{\"time\":");
        let p = &self.pose;
        number(&mut s, p.time);
        s.push_str(",\"position\":");
        array(&mut s, &p.position);
        s.push_str(",\"attitude\":");
        array(&mut s, &p.attitude);
        s.push_str(",\"omega\":");
        array(&mut s, &p.omega);
        if let Some(r) = &self.reference {
            s.push_str(",\"reference\":");
            array(&mut s, r);
        }
        s.push('}');
        s
    }
}

/// `{"name": [values…], …}`.
pub fn columns_json(columns: &[(String, Vec<f64>)]) -> String {
    let mut s =
        String::with_capacity(columns.iter().map(|(_, v)| v.len() * 20).sum::<usize>() + 64);
    s.push('{');
    for (i, (name, values)) in columns.iter().enumerate() {
        if i > 0 {
            s.push(',');
        }
        s.push('"');
        s.push_str(name);
        s.push_str("\":");
        array(&mut s, values);
    }
    s.push('}');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_the_plants_datagrams() {
        let sent = telemetry::Frame {
            time: 1.5,
            position: [1.0, 2.0, 3.0],
            attitude: [0.1, 0.2, 0.3],
            omega: [400.0, 401.0, 402.0, 403.0],
        };
        let f = decode(&sent.encode()).unwrap();
        assert_eq!(f.pose, sent);
        assert_eq!(f.reference, None);
        assert_eq!(
            f.to_json(),
            "{\"time\":1.5,\"position\":[1.0,2.0,3.0],\"attitude\":[0.1,0.2,0.3],\"omega\":[400.0,401.0,402.0,403.0]}"
        );
    }

    #[test]
    fn rejects_what_is_not_a_frame() {
        assert_eq!(decode(b"hello"), Err(Rejected::Malformed));
        assert_eq!(decode(&[0u8; 1500]), Err(Rejected::Oversized));
    }
}
