//! The lines of an FMU's `resources/parameters.txt` (read by the export layer at
//! instantiation, written by `quadfmu import` and `quadfmu-package ssp`): `name = value`,
//! the value plain up to a `#` comment, or a JSON string when it holds a `#`, a line
//! break or surrounding blanks.

/// The value after `=`: a JSON string (`"…"`, then at most a comment), or the text up to
/// a `#`, trimmed.
pub fn value(text: &str) -> Result<String, String> {
    if !text.starts_with('"') {
        return Ok(text.split('#').next().unwrap_or("").trim().to_string());
    }
    let mut strings = serde_json::Deserializer::from_str(text).into_iter::<String>();
    let value = match strings.next() {
        Some(Ok(value)) => value,
        Some(Err(e)) => return Err(format!("{text}: not a JSON string ({e})")),
        None => return Err(format!("{text}: not a JSON string")),
    };
    let rest = text[strings.byte_offset()..].trim();
    if !rest.is_empty() && !rest.starts_with('#') {
        return Err(format!("{text}: text after the quoted value"));
    }
    Ok(value)
}

/// The line of `parameters.txt` that gives `name` the start value `value`: plain, or a
/// JSON string when the plain form would not read back as `value`.
pub fn line(name: &str, value: &str) -> String {
    let plain = !value.is_empty()
        && value.trim() == value
        && !value.starts_with('"')
        && !value.contains(['#', '\n', '\r']);
    if plain {
        format!("{name} = {value}\n")
    } else {
        // A String serializes infallibly.
        let quoted = serde_json::to_string(value).unwrap_or_default();
        format!("{name} = {quoted}\n")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_read_back_as_written() {
        for value in [
            "circle",
            "a # not a comment",
            "[[obstacle]]\nbox = [1, 2, 3]",
            " padded ",
            "",
            "\"quoted\"",
            "ünïcode\ttab",
        ] {
            let written = line("world", value);
            let (_, text) = written.trim_end_matches('\n').split_once('=').unwrap();
            assert_eq!(self::value(text.trim()).unwrap(), value, "{written}");
        }
        assert_eq!(line("m", "1.5"), "m = 1.5\n");
        assert_eq!(value("1.5 # kg").unwrap(), "1.5");
        assert_eq!(value("\"a#b\" # note").unwrap(), "a#b");
        assert!(
            value("\"a\" b")
                .unwrap_err()
                .contains("text after the quoted value")
        );
        assert!(value("\"open").unwrap_err().contains("not a JSON string"));
    }
}
