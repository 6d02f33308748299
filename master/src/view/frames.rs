//! Frames the viewer draws: decoded from telemetry datagrams or taken from a running
//! simulation, and written as the JSON the page reads.

/// Telemetry datagram layout, as the Quadrotor FMU sends it (plant/src/telemetry.rs):
/// b"QFT1", then little-endian f64 time, x, y, z, phi, theta, psi, omega[1..4].
pub const MAGIC: &[u8; 4] = b"QFT1";
pub const DATAGRAM_LEN: usize = 4 + 11 * 8;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub time: f64,
    pub position: [f64; 3],
    pub attitude: [f64; 3],
    pub omega: [f64; 4],
    pub reference: Option<[f64; 4]>,
}

#[derive(Debug, PartialEq)]
pub enum Rejected {
    Malformed,
    Oversized,
}

/// Decodes one datagram; anything but exactly one well-formed frame is rejected.
pub fn decode(datagram: &[u8]) -> Result<Frame, Rejected> {
    if datagram.len() > DATAGRAM_LEN {
        return Err(Rejected::Oversized);
    }
    if datagram.len() != DATAGRAM_LEN || &datagram[..4] != MAGIC {
        return Err(Rejected::Malformed);
    }
    let v: Vec<f64> = datagram[4..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
        .collect();
    if v.iter().any(|x| !x.is_finite()) {
        return Err(Rejected::Malformed);
    }
    Ok(Frame {
        time: v[0],
        position: [v[1], v[2], v[3]],
        attitude: [v[4], v[5], v[6]],
        omega: [v[7], v[8], v[9], v[10]],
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
        number(&mut s, self.time);
        s.push_str(",\"position\":");
        array(&mut s, &self.position);
        s.push_str(",\"attitude\":");
        array(&mut s, &self.attitude);
        s.push_str(",\"omega\":");
        array(&mut s, &self.omega);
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

    fn datagram(values: [f64; 11]) -> Vec<u8> {
        let mut d = MAGIC.to_vec();
        for v in values {
            d.extend_from_slice(&v.to_le_bytes());
        }
        d
    }

    #[test]
    fn decodes_the_plants_datagrams() {
        let f = decode(&datagram([
            1.5, 1.0, 2.0, 3.0, 0.1, 0.2, 0.3, 400.0, 401.0, 402.0, 403.0,
        ]))
        .unwrap();
        assert_eq!(f.time, 1.5);
        assert_eq!(f.position, [1.0, 2.0, 3.0]);
        assert_eq!(f.attitude, [0.1, 0.2, 0.3]);
        assert_eq!(f.omega, [400.0, 401.0, 402.0, 403.0]);
        assert_eq!(
            f.to_json(),
            "{\"time\":1.5,\"position\":[1.0,2.0,3.0],\"attitude\":[0.1,0.2,0.3],\"omega\":[400.0,401.0,402.0,403.0]}"
        );
    }

    #[test]
    fn rejects_what_is_not_a_frame() {
        let good = datagram([0.0; 11]);
        assert_eq!(decode(&good[..50]), Err(Rejected::Malformed));
        let mut wrong = good.clone();
        wrong[0] = b'X';
        assert_eq!(decode(&wrong), Err(Rejected::Malformed));
        let mut long = good.clone();
        long.extend_from_slice(&[0; 500]);
        assert_eq!(decode(&long), Err(Rejected::Oversized));
        let nan = datagram([f64::NAN; 11]);
        assert_eq!(decode(&nan), Err(Rejected::Malformed));
    }
}
