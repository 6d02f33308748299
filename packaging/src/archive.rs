//! The FMU archive layout: modelDescription.xml, binaries/linux64/<id>.so (and
//! binaries/win64/<id>.dll when cross-built), resources/.

use std::io::Write;
use std::path::Path;

use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipWriter};

/// The FMI 2.0 platform folder of the machine building the archive.
pub const PLATFORM: &str = "linux64";
/// The FMI 3.0 platform tuples of the Linux and the Windows binaries.
pub const PLATFORM3: &str = "x86_64-linux";
pub const PLATFORM3_WINDOWS: &str = "x86_64-windows";

/// A model's binary for one FMI platform: its folder, the library's file extension, its
/// bytes.
pub struct Binary<'a> {
    pub platform: &'a str,
    pub extension: &'a str,
    pub bytes: &'a [u8],
}

/// Writes the archive next to `path` and renames it into place, so a failure never
/// leaves a partial FMU behind.
/// `resources` are (file name, contents) pairs placed under resources/.
pub fn write_fmu(
    path: &Path,
    xml: &str,
    identifier: &str,
    binaries: &[Binary],
    resources: &[(String, Vec<u8>)],
) -> Result<(), String> {
    let partial = path.with_extension("fmu.partial");
    let result = write_entries(&partial, xml, identifier, binaries, resources)
        .and_then(|()| std::fs::rename(&partial, path).map_err(|e| e.to_string()));
    if result.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    result.map_err(|e| format!("{}: {e}", path.display()))
}

fn write_entries(
    path: &Path,
    xml: &str,
    identifier: &str,
    binaries: &[Binary],
    resources: &[(String, Vec<u8>)],
) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| e.to_string())?;
    let mut zip = ZipWriter::new(file);
    let options = SimpleFileOptions::default().compression_method(CompressionMethod::Deflated);
    let io = |e: std::io::Error| e.to_string();
    let zerr = |e: zip::result::ZipError| e.to_string();
    // Zip paths always use forward slashes, whatever the host.
    zip.start_file("modelDescription.xml", options)
        .map_err(zerr)?;
    zip.write_all(xml.as_bytes()).map_err(io)?;
    // The libraries are stored, not deflated: every master unpacks them on every run, and
    // inflating a megabyte cost more than the rest of loading.
    let executable = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Stored)
        .unix_permissions(0o755);
    for b in binaries {
        zip.add_directory(format!("binaries/{}/", b.platform), options)
            .map_err(zerr)?;
        zip.start_file(
            format!("binaries/{}/{identifier}.{}", b.platform, b.extension),
            executable,
        )
        .map_err(zerr)?;
        zip.write_all(b.bytes).map_err(io)?;
    }
    zip.add_directory("resources/", options).map_err(zerr)?;
    for (name, contents) in resources {
        zip.start_file(format!("resources/{name}"), options)
            .map_err(zerr)?;
        zip.write_all(contents).map_err(io)?;
    }
    zip.finish().map_err(zerr)?;
    Ok(())
}
