//! The files `quadfmu` brings along: the bundled seed scenario and the stock Quadrotor
//! FMU, from a checkout (target/fmu above the working directory or the binary) or, in a
//! binary copied elsewhere, the copies embedded when it was built.

use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow};

mod embedded {
    include!(concat!(env!("OUT_DIR"), "/embedded.rs"));
}

/// Whether `path` is a zip archive at all (an FMU or an SSP is one).
pub fn is_zip(path: &Path) -> bool {
    std::fs::File::open(path).is_ok_and(|f| zip::ZipArchive::new(f).is_ok())
}

/// Whether `path` is an FMU archive (a modelDescription.xml at its root) rather than an
/// SSP (a SystemStructure.ssd).
pub fn is_fmu(path: &Path) -> bool {
    let Ok(file) = std::fs::File::open(path) else {
        return false;
    };
    let Ok(zip) = zip::ZipArchive::new(file) else {
        return false;
    };
    let names: Vec<&str> = zip.file_names().collect();
    names.contains(&"modelDescription.xml") && !names.contains(&"SystemStructure.ssd")
}

/// The working directory, then the binary's: where a checkout's files are looked for.
pub fn search_starts() -> Vec<PathBuf> {
    std::env::current_dir()
        .into_iter()
        .chain(
            std::env::current_exe()
                .ok()
                .and_then(|p| p.parent().map(Path::to_path_buf)),
        )
        .collect()
}

/// The first of `starts` and their ancestors that holds `relative`.
pub fn find_upwards(starts: &[PathBuf], relative: &str) -> Option<PathBuf> {
    starts
        .iter()
        .flat_map(|p| p.ancestors())
        .find(|d| d.join(relative).is_file())
        .map(|d| d.join(relative))
}

/// A file the binary carries, written to a temporary directory (kept while it is used).
fn unpack(bytes: &[u8], name: &str) -> Result<(PathBuf, tempfile::TempDir)> {
    let dir = tempfile::Builder::new().prefix("quadfmu-").tempdir()?;
    let path = dir.path().join(name);
    std::fs::write(&path, bytes)?;
    Ok((path, dir))
}

/// The path of a bundled file: `$env`, else `target/fmu/<name>` in a checkout above the
/// working directory or the binary, else the embedded copy. The error says where it looked.
fn bundled(
    env: &str,
    name: &str,
    embedded: Option<&[u8]>,
    what: &str,
) -> Result<(PathBuf, Option<tempfile::TempDir>)> {
    if let Some(p) = std::env::var_os(env) {
        return Ok((PathBuf::from(p), None));
    }
    let starts = search_starts();
    let relative = format!("target/fmu/{name}");
    if let Some(p) = find_upwards(&starts, &relative) {
        return Ok((p, None));
    }
    if let Some(bytes) = embedded {
        let (path, dir) = unpack(bytes, name)?;
        return Ok((path, Some(dir)));
    }
    let places: Vec<String> = starts.iter().map(|s| s.display().to_string()).collect();
    Err(anyhow!(
        "no {what} found: looked at ${env} (not set), for {relative} in and above {}, and in this binary (built before `make fmus`, so it has none); run `make fmus`, or give the file",
        places.join(" and ")
    ))
}

/// The bundled seed scenario, CircleTracking.ssp.
pub fn bundled_system() -> Result<(PathBuf, Option<tempfile::TempDir>)> {
    bundled(
        "QUADFMU_SSP",
        "CircleTracking.ssp",
        embedded::SYSTEM,
        "system given and no bundled seed scenario",
    )
}

/// The stock Quadrotor FMU (the binary `quadfmu import` builds on).
pub fn quadrotor_fmu() -> Result<(PathBuf, Option<tempfile::TempDir>)> {
    bundled(
        "QUADFMU_QUADROTOR",
        "Quadrotor.fmu",
        embedded::QUADROTOR,
        "stock Quadrotor FMU (--base)",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_bundled_file_says_where_it_looked() {
        let err = bundled(
            "QUADFMU_TEST_NEVER_SET",
            "NoSuchSystem.ssp",
            None,
            "system given and no bundled seed scenario",
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.starts_with("no system given and no bundled seed scenario found"),
            "{err}"
        );
        assert!(err.contains("$QUADFMU_TEST_NEVER_SET (not set)"), "{err}");
        assert!(
            err.contains("target/fmu/NoSuchSystem.ssp in and above"),
            "{err}"
        );
        let cwd = std::env::current_dir().unwrap();
        assert!(err.contains(&cwd.display().to_string()), "{err}");
        assert!(err.contains("run `make fmus`"), "{err}");
    }

    #[test]
    fn an_embedded_copy_is_unpacked_when_nothing_else_is_found() {
        let (path, dir) = bundled(
            "QUADFMU_TEST_NEVER_SET",
            "NoSuchSystem.ssp",
            Some(b"bytes"),
            "test file",
        )
        .unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"bytes");
        assert!(dir.is_some());
    }
}
