//! FMUs made with pythonfmu embed a Python interpreter: their library leaves the Python
//! C API (`Py_Initialize`, …) undefined and expects it in the global symbol namespace,
//! where a Python host has it. In a non-Python host like this one, libpython must be
//! loaded globally before such an FMU is: that is what `prepare` does.
//!
//! libpython is found through `$QUADFMU_LIBPYTHON` (a path), else by asking the `python3`
//! on PATH for its `LIBDIR/LDLIBRARY` — the interpreter pythonfmu was run with.

use std::path::Path;
use std::process::Command;

/// If `library` needs the Python C API, loads libpython with RTLD_GLOBAL (kept for the
/// life of the process).
pub fn prepare(library: &Path) -> Result<(), String> {
    if !needs_python(library)? {
        return Ok(());
    }
    let path = locate_libpython()?;
    let flags = libloading::os::unix::RTLD_NOW | libloading::os::unix::RTLD_GLOBAL;
    // SAFETY: loading libpython runs no Python code; the FMU initialises the interpreter.
    let lib = unsafe { libloading::os::unix::Library::open(Some(&path), flags) }.map_err(|e| {
        format!(
            "this FMU embeds Python and needs libpython loaded globally; loading {path} failed: {e}"
        )
    })?;
    // The interpreter must stay loaded as long as any FMU might use it.
    std::mem::forget(lib);
    Ok(())
}

/// Whether the FMU at `fmu` carries a Linux library that imports the Python C API (a
/// pythonfmu FMU): its instances share one interpreter, whatever thread calls them.
pub fn embeds_python(fmu: &Path) -> bool {
    use std::io::Read;
    let Ok(file) = std::fs::File::open(fmu) else {
        return false;
    };
    let Ok(mut zip) = zip::ZipArchive::new(file) else {
        return false;
    };
    let names: Vec<String> = zip
        .file_names()
        .filter(|n| n.starts_with("binaries/linux64/") && n.ends_with(".so"))
        .map(String::from)
        .collect();
    names.iter().any(|name| {
        let mut bytes = Vec::new();
        zip.by_name(name)
            .is_ok_and(|mut f| f.read_to_end(&mut bytes).is_ok())
            && imports_python(&bytes)
    })
}

fn imports_python(data: &[u8]) -> bool {
    use object::{Object, ObjectSymbol};
    object::File::parse(data).is_ok_and(|elf| {
        elf.dynamic_symbols()
            .any(|s| s.is_undefined() && s.name_bytes() == Ok(b"Py_Initialize"))
    })
}

/// Whether an ELF library imports the Python C API. Only its dynamic symbol table is
/// read (a library is a megabyte; the table a few kilobytes); a file that is not ELF
/// (another platform's library) imports nothing this host could provide.
fn needs_python(library: &Path) -> Result<bool, String> {
    use object::{Object, ObjectSymbol};
    let file = std::fs::File::open(library).map_err(|e| format!("{}: {e}", library.display()))?;
    let data = object::ReadCache::new(file);
    let Ok(elf) = object::File::parse(&data) else {
        return Ok(false);
    };
    Ok(elf
        .dynamic_symbols()
        .any(|s| s.is_undefined() && s.name_bytes() == Ok(b"Py_Initialize")))
}

fn locate_libpython() -> Result<String, String> {
    if let Ok(path) = std::env::var("QUADFMU_LIBPYTHON") {
        return Ok(path);
    }
    let script = "import os, sysconfig as s; print(os.path.join(s.get_config_var('LIBDIR'), s.get_config_var('LDLIBRARY')))";
    let out = Command::new("python3").args(["-c", script]).output().map_err(|e| {
        format!("this FMU embeds Python; set QUADFMU_LIBPYTHON to libpython3.X.so (python3 not found: {e})")
    })?;
    let path = String::from_utf8_lossy(&out.stdout).trim().to_string();
    if !out.status.success() || !Path::new(&path).exists() {
        return Err(format!(
            "this FMU embeds Python; python3 reports libpython at \"{path}\", which does not exist \
             (a Python built without a shared library?): set QUADFMU_LIBPYTHON"
        ));
    }
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_library_without_the_python_c_api_needs_nothing() {
        // This test binary is ELF and does not import Py_Initialize.
        let me = std::env::current_exe().unwrap();
        assert_eq!(needs_python(&me), Ok(false));
        let dir = tempfile::tempdir().unwrap();
        let text = dir.path().join("not-elf.so");
        std::fs::write(&text, "Py_Initialize").unwrap();
        assert_eq!(needs_python(&text), Ok(false));
        let missing = needs_python(&dir.path().join("missing.so")).unwrap_err();
        assert!(missing.contains("missing.so"), "{missing}");
    }
}
