//! A quadfmu FMU with other start values: the same binaries, a `resources/parameters.txt`
//! that the export layer reads at instantiation, and the modelDescription.xml (and so the
//! GUID) the binary itself generates with those values. How `quadfmu import` makes a
//! vehicle's plant, and how an SSP carries String and Enumeration values that not every
//! master reads from a parameter binding.

use std::ffi::{CString, c_char};
use std::io::{Read as _, Write as _};
use std::path::Path;

use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipArchive, ZipWriter};

/// Where the start values go inside the FMU (the export layer's `fmu::defaults`).
pub const PARAMETERS: &str = "resources/parameters.txt";

/// Whether `fmu` is a quadfmu FMU, whose binary can describe itself with other start
/// values.
pub fn is_quadfmu(fmu: &Path) -> bool {
    model_description::read::text_of_fmu(fmu)
        .is_ok_and(|xml| xml.contains("generationTool=\"quadfmu "))
}

/// Writes `out`: `fmu` with the start values `parameters` (`name = value` lines) over the
/// ones it has, and `extra` files added (path in the archive, bytes).
pub fn derive(
    fmu: &Path,
    parameters: &str,
    extra: &[(&str, Vec<u8>)],
    out: &Path,
) -> Result<(), String> {
    let at = |e: String| format!("{}: {e}", fmu.display());
    let file = std::fs::File::open(fmu).map_err(|e| at(e.to_string()))?;
    let mut zip = ZipArchive::new(file).map_err(|e| at(format!("not an FMU archive: {e}")))?;
    let old = match zip.by_name(PARAMETERS) {
        Ok(mut f) => {
            let mut text = String::new();
            f.read_to_string(&mut text).map_err(|e| at(e.to_string()))?;
            text
        }
        Err(_) => String::new(),
    };
    // Later lines win (fmu::defaults applies them in order).
    let text = if old.is_empty() || old.ends_with('\n') {
        format!("{old}{parameters}")
    } else {
        format!("{old}\n{parameters}")
    };
    let xml = describe(&mut zip, fmu, &text)?;
    let partial = out.with_extension("fmu.partial");
    let result = (|| -> Result<(), String> {
        let created = std::fs::File::create(&partial).map_err(|e| e.to_string())?;
        let mut dst = ZipWriter::new(created);
        let options = SimpleFileOptions::default().compression_method(CompressionMethod::Deflated);
        let zerr = |e: zip::result::ZipError| e.to_string();
        let replaced: Vec<&str> = ["modelDescription.xml", PARAMETERS]
            .into_iter()
            .chain(extra.iter().map(|(name, _)| *name))
            .collect();
        for i in 0..zip.len() {
            let mut entry = zip.by_index(i).map_err(zerr)?;
            let name = entry.name().to_string();
            if entry.is_dir() || replaced.contains(&name.as_str()) {
                continue;
            }
            let mut bytes = Vec::new();
            entry.read_to_end(&mut bytes).map_err(|e| e.to_string())?;
            let opts = options.unix_permissions(entry.unix_mode().unwrap_or(0o644));
            dst.start_file(name, opts).map_err(zerr)?;
            dst.write_all(&bytes).map_err(|e| e.to_string())?;
        }
        let files = [
            ("modelDescription.xml", xml.into_bytes()),
            (PARAMETERS, text.into_bytes()),
        ];
        for (name, bytes) in files
            .iter()
            .map(|(n, b)| (*n, b))
            .chain(extra.iter().map(|(n, b)| (*n, b)))
        {
            dst.start_file(name, options).map_err(zerr)?;
            dst.write_all(bytes).map_err(|e| e.to_string())?;
        }
        dst.finish().map_err(zerr)?;
        std::fs::rename(&partial, out).map_err(|e| e.to_string())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    result.map_err(|e| format!("{}: {e}", out.display()))
}

/// The modelDescription.xml the FMU's Linux binary generates with `parameters`, in the
/// FMU's own FMI version.
fn describe(
    zip: &mut ZipArchive<std::fs::File>,
    fmu: &Path,
    parameters: &str,
) -> Result<String, String> {
    let at = |e: String| format!("{}: {e}", fmu.display());
    let mut xml = String::new();
    zip.by_name("modelDescription.xml")
        .map_err(|_| at("no modelDescription.xml".into()))?
        .read_to_string(&mut xml)
        .map_err(|e| at(e.to_string()))?;
    let md = model_description::read::parse(&xml).map_err(&at)?;
    let id = md
        .co_simulation
        .as_ref()
        .map(|c| c.model_identifier.clone())
        .or(md.model_exchange.clone())
        .ok_or_else(|| at("neither Co-Simulation nor Model Exchange".into()))?;
    let (three, folder) = match md.fmi_version.starts_with("3.") {
        true => (true, "x86_64-linux"),
        false => (false, "linux64"),
    };
    let inside = format!("binaries/{folder}/{id}.so");
    let mut bytes = Vec::new();
    zip.by_name(&inside)
        .map_err(|_| {
            at(format!(
                "no {inside}: start values are made by the Linux binary"
            ))
        })?
        .read_to_end(&mut bytes)
        .map_err(|e| at(e.to_string()))?;
    let dir = tempfile::tempdir().map_err(|e| format!("temporary directory: {e}"))?;
    let path = dir.path().join(format!("{id}.so"));
    std::fs::write(&path, &bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    type Describe = unsafe extern "C" fn(*const c_char, *mut c_char, usize) -> usize;
    let symbol: &[u8] = if three {
        b"quadfmu_model_description3"
    } else {
        b"quadfmu_model_description_with"
    };
    // SAFETY: loading runs no initialisers beyond Rust's own; quadfmu's export layer.
    let library = unsafe { libloading::Library::new(&path) }.map_err(|e| at(e.to_string()))?;
    // SAFETY: the export layer defines the symbol with exactly the `Describe` signature.
    let f: libloading::Symbol<Describe> = unsafe { library.get(symbol) }.map_err(|_| {
        at("not a quadfmu FMU: its binary cannot describe other start values".into())
    })?;
    let text = CString::new(parameters).map_err(|_| at("start values contain NUL".into()))?;
    // SAFETY: a NUL-terminated string; a NULL buffer of capacity 0 only asks the length.
    let n = unsafe { f(text.as_ptr(), std::ptr::null_mut(), 0) };
    let mut buffer = vec![0u8; n + 1];
    // SAFETY: the same string; the buffer holds `buffer.len()` writable bytes.
    unsafe { f(text.as_ptr(), buffer.as_mut_ptr().cast(), buffer.len()) };
    buffer.truncate(n);
    let xml = String::from_utf8(buffer).map_err(|_| at("the description is not UTF-8".into()))?;
    match xml.strip_prefix("error: ") {
        Some(why) => Err(at(format!("the start values are refused: {why}"))),
        None => Ok(xml),
    }
}
