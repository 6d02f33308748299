//! Start values an FMU can carry in `resources/parameters.txt`, over the model's built-in
//! defaults: how one binary serves many vehicles (`quadfmu import` writes the file).
//!
//! One `name = value` per line; `#` starts a comment. A value that holds a `#`, a line
//! break or surrounding blanks (a String's) is written as a JSON string, `name = "…"`:
//! `model_description::parameters::line` writes either form. Only parameters may be given. The values become the
//! instance's start values (also after a reset), and the modelDescription.xml — and so
//! the GUID — is the one generated with them.

use std::path::PathBuf;

use model_description::{Causality, Kind};

use crate::Model;

pub const PARAMETERS_FILE: &str = "parameters.txt";

/// The model with `text`'s values applied to its defaults, checked together.
pub fn apply<M: Model>(text: &str) -> Result<M, String> {
    let mut model = M::new();
    let variables = M::variables();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let at = |why: String| format!("{PARAMETERS_FILE} line {}: {why}", n + 1);
        let (name, value) = line
            .split_once('=')
            .ok_or_else(|| at(format!("\"{line}\" is not name = value")))?;
        let name = name.trim();
        let value = model_description::parameters::value(value.trim()).map_err(at)?;
        let value = value.as_str();
        let v = variables
            .iter()
            .find(|v| v.name == name)
            .ok_or_else(|| at(format!("no variable named {name}")))?;
        if v.causality != Causality::Parameter {
            return Err(at(format!("{name} is not a parameter")));
        }
        let bad = |what: &str| at(format!("{name} = {value}: not {what}"));
        match &v.kind {
            Kind::Real { check, field, .. } => {
                let x: f64 = value.parse().map_err(|_| bad("a number"))?;
                check
                    .check(x)
                    .map_err(|why| at(format!("{name} = {why}")))?;
                *(field.access)(&mut model) = x;
            }
            Kind::Integer { check, field } => {
                let x: i32 = value.parse().map_err(|_| bad("an integer"))?;
                check
                    .check(f64::from(x))
                    .map_err(|why| at(format!("{name} = {why}")))?;
                *(field.access)(&mut model) = x;
            }
            Kind::Enumeration { ty, field } => {
                let item = ty
                    .items
                    .iter()
                    .find(|i| i.name == value || value.parse() == Ok(i.value))
                    .ok_or_else(|| bad(&format!("a value of {}", ty.name)))?;
                *(field.access)(&mut model) = item.value;
            }
            Kind::Boolean { field } => {
                *(field.access)(&mut model) = match value {
                    "true" | "1" => true,
                    "false" | "0" => false,
                    _ => return Err(bad("true or false")),
                }
            }
            Kind::String { field } => *(field.access)(&mut model) = value.to_string(),
        }
    }
    model
        .validate()
        .map_err(|e| format!("{PARAMETERS_FILE}: {e}"))?;
    Ok(model)
}

/// The directory an `fmuResourceLocation` URI names (`file:///dir`, `file:/dir`), with
/// percent-escapes decoded; `None` if it is not a `file:` URI. On Windows a drive letter
/// follows the slash (`file:///C:/dir`, RFC 8089): the path is `C:/dir`.
pub fn resource_dir(uri: &str) -> Option<PathBuf> {
    path_of_file_uri(uri, cfg!(windows)).map(PathBuf::from)
}

fn path_of_file_uri(uri: &str, windows: bool) -> Option<String> {
    let rest = uri
        .strip_prefix("file://")
        .or_else(|| uri.strip_prefix("file:"))?;
    // "file://localhost/x" and "file:///x" both name /x.
    let path = rest.strip_prefix("localhost").unwrap_or(rest);
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let escaped = (bytes[i] == b'%' && i + 2 < bytes.len())
            .then(|| std::str::from_utf8(&bytes[i + 1..i + 3]).ok())
            .flatten()
            .and_then(|hex| u8::from_str_radix(hex, 16).ok());
        if let Some(b) = escaped {
            out.push(b);
            i += 3;
            continue;
        }
        out.push(bytes[i]);
        i += 1;
    }
    let path = String::from_utf8(out).ok()?;
    let drive = path.as_bytes().get(1).is_some_and(u8::is_ascii_alphabetic)
        && path.as_bytes().get(2) == Some(&b':');
    Some(match (windows && drive, path.strip_prefix('/')) {
        (true, Some(rest)) => rest.to_string(),
        _ => path,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_uris_become_paths() {
        assert_eq!(
            resource_dir("file:///tmp/my%20fmu/resources"),
            Some(PathBuf::from("/tmp/my fmu/resources"))
        );
        assert_eq!(resource_dir("file:/tmp/x"), Some(PathBuf::from("/tmp/x")));
        assert_eq!(
            resource_dir("file://localhost/tmp/x"),
            Some(PathBuf::from("/tmp/x"))
        );
        assert_eq!(resource_dir("http://x/y"), None);
        // A Windows master's URI: the drive letter after the slash.
        assert_eq!(
            path_of_file_uri("file:///C:/Users/me/fmu/resources", true).as_deref(),
            Some("C:/Users/me/fmu/resources")
        );
        assert_eq!(
            path_of_file_uri("file:///C:/x", false).as_deref(),
            Some("/C:/x")
        );
    }
}
