//! STL meshes: read (ASCII or binary), write (binary). Units are the caller's.

use std::path::Path;

use nalgebra::Point3;

use anyhow::{Error, Result};

pub type Triangle = [Point3<f64>; 3];

pub fn read(path: &Path) -> Result<Vec<Triangle>> {
    let bytes = std::fs::read(path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    parse(&bytes).map_err(|why| Error::msg(format!("{}: not an STL mesh: {why}", path.display())))
}

pub fn parse(bytes: &[u8]) -> std::result::Result<Vec<Triangle>, String> {
    // A binary STL has exactly 84 + 50·n bytes; anything else starting "solid" is ASCII.
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if bytes.len() == 84 + 50 * n {
            let f = |o: usize| {
                f64::from(f32::from_le_bytes([
                    bytes[o],
                    bytes[o + 1],
                    bytes[o + 2],
                    bytes[o + 3],
                ]))
            };
            return Ok((0..n)
                .map(|k| {
                    let base = 84 + 50 * k + 12;
                    std::array::from_fn(|v| {
                        Point3::new(f(base + 12 * v), f(base + 12 * v + 4), f(base + 12 * v + 8))
                    })
                })
                .collect());
        }
    }
    let text = std::str::from_utf8(bytes).map_err(|_| "neither binary nor ASCII")?;
    if !text.trim_start().starts_with("solid") {
        return Err("neither binary nor ASCII".into());
    }
    let mut vertices = Vec::new();
    for line in text.lines() {
        let mut words = line.split_whitespace();
        if words.next() == Some("vertex") {
            let v: Vec<f64> = words.filter_map(|w| w.parse().ok()).collect();
            if v.len() != 3 {
                return Err(format!("bad vertex line \"{}\"", line.trim()));
            }
            vertices.push(Point3::new(v[0], v[1], v[2]));
        }
    }
    if vertices.len() % 3 != 0 || vertices.is_empty() {
        return Err(format!("{} vertices do not make triangles", vertices.len()));
    }
    Ok(vertices.chunks(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// A binary STL of `triangles`.
pub fn encode(triangles: &[Triangle]) -> Vec<u8> {
    let mut out = vec![0u8; 80];
    out[..19].copy_from_slice(b"quadfmu import mesh");
    out.extend_from_slice(&(triangles.len() as u32).to_le_bytes());
    for t in triangles {
        let n = (t[1] - t[0])
            .cross(&(t[2] - t[0]))
            .try_normalize(1e-30)
            .unwrap_or_default();
        for v in std::iter::once(n.into()).chain(t.iter().copied()) {
            let v: Point3<f64> = v;
            for c in [v.x, v.y, v.z] {
                out.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binary_round_trip_and_ascii() {
        let tri = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.5),
        ];
        let bytes = encode(&[tri]);
        assert_eq!(bytes.len(), 84 + 50);
        assert_eq!(parse(&bytes).unwrap(), vec![tri]);
        let ascii = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0.5\nendloop\nendfacet\nendsolid t\n";
        assert_eq!(parse(ascii.as_bytes()).unwrap(), vec![tri]);
        assert!(parse(b"garbage").is_err());
    }
}
