//! FMUs made with pythonfmu embed a Python interpreter. Python's extension modules expect
//! the interpreter's symbols in the global namespace, but an FMU library (and so the
//! libpython it links) is loaded with local scope. In a non-Python host like this one,
//! libpython must therefore be loaded globally first.

use std::path::Path;

/// If `library` links libpython, loads that libpython with RTLD_GLOBAL (kept for the
/// life of the process).
pub fn prepare(library: &Path) -> Result<(), String> {
    let bytes = std::fs::read(library).map_err(|e| format!("{}: {e}", library.display()))?;
    let Some(name) = needed_libpython(&bytes) else {
        return Ok(());
    };
    let flags = libloading::os::unix::RTLD_NOW | libloading::os::unix::RTLD_GLOBAL;
    // SAFETY: loading libpython runs no code until the FMU initialises the interpreter.
    let lib = unsafe { libloading::os::unix::Library::open(Some(&name), flags) }.map_err(|e| {
        format!("this FMU embeds Python and needs {name} loaded globally, which failed: {e}")
    })?;
    // The interpreter must stay loaded as long as any FMU might use it.
    std::mem::forget(lib);
    Ok(())
}

/// The `libpython3.X.so...` name among the strings of an ELF library, if any.
fn needed_libpython(bytes: &[u8]) -> Option<String> {
    let key = b"libpython3";
    let start = bytes.windows(key.len()).position(|w| w == key)?;
    let end = bytes[start..].iter().position(|&b| b == 0)? + start;
    let name = std::str::from_utf8(&bytes[start..end]).ok()?;
    name.contains(".so").then(|| name.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_needed_libpython_name() {
        let elf = b"\x7fELF....\0libc.so.6\0libpython3.11.so.1.0\0libm.so.6\0";
        assert_eq!(
            needed_libpython(elf).as_deref(),
            Some("libpython3.11.so.1.0")
        );
        assert_eq!(needed_libpython(b"\0libc.so.6\0"), None);
    }
}
