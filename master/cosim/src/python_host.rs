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
    let bytes = std::fs::read(library).map_err(|e| format!("{}: {e}", library.display()))?;
    if !needs_python(&bytes) {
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

/// Whether an ELF library refers to the Python C API (its symbol names are in the
/// dynamic string table; memchr's searcher reads a few MB in well under a millisecond).
fn needs_python(bytes: &[u8]) -> bool {
    memchr::memmem::find(bytes, b"\0Py_Initialize").is_some()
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
    fn recognises_a_library_that_needs_the_python_c_api() {
        assert!(needs_python(b"\x7fELF\0\0PyBool_FromLong\0Py_Initialize\0"));
        assert!(!needs_python(b"\x7fELF\0fmi2DoStep\0"));
    }
}
