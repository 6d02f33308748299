//! A built model library, loaded to ask it for its own description.

use std::ffi::c_char;
use std::path::Path;

use libloading::{Library, Symbol};

type TextFn = unsafe extern "C" fn(*mut c_char, usize) -> usize;

pub struct ModelLibrary {
    library: Library,
    name: String,
}

impl ModelLibrary {
    pub fn open(path: &Path) -> Result<Self, String> {
        // SAFETY: loading runs no initialisers beyond Rust's own; the library is ours.
        let library = unsafe { Library::new(path) }
            .map_err(|e| format!("cannot load {}: {e}", path.display()))?;
        Ok(ModelLibrary {
            library,
            name: path.display().to_string(),
        })
    }

    fn text(&self, symbol: &[u8]) -> Result<String, String> {
        // SAFETY: the symbol is defined by fmu::export_fmu! with exactly this signature.
        let f: Symbol<TextFn> = unsafe { self.library.get(symbol) }.map_err(|e| {
            format!(
                "{} is not a quadfmu model library (no {}): {e}",
                self.name,
                String::from_utf8_lossy(symbol)
            )
        })?;
        // SAFETY: a NULL buffer of capacity 0 only asks for the length.
        let len = unsafe { f(std::ptr::null_mut(), 0) };
        let mut buffer = vec![0u8; len + 1];
        // SAFETY: the buffer holds `buffer.len()` writable bytes.
        unsafe { f(buffer.as_mut_ptr() as *mut c_char, buffer.len()) };
        buffer.truncate(len);
        String::from_utf8(buffer).map_err(|_| format!("{}: description is not UTF-8", self.name))
    }

    pub fn model_description(&self) -> Result<String, String> {
        self.text(b"quadfmu_model_description")
    }

    /// The FMI 3.0 modelDescription.xml of the same binary.
    pub fn model_description3(&self) -> Result<String, String> {
        type Describe3 = unsafe extern "C" fn(*const c_char, *mut c_char, usize) -> usize;
        // SAFETY: the symbol is defined by fmu::export_fmu! with exactly this signature.
        let f: Symbol<Describe3> = unsafe { self.library.get(b"quadfmu_model_description3") }
            .map_err(|e| format!("{} has no FMI 3.0 description: {e}", self.name))?;
        // SAFETY: NULL parameters ask for the built-in start values; a NULL buffer of
        // capacity 0 only asks for the length.
        let len = unsafe { f(std::ptr::null(), std::ptr::null_mut(), 0) };
        let mut buffer = vec![0u8; len + 1];
        // SAFETY: the buffer holds `buffer.len()` writable bytes.
        unsafe {
            f(
                std::ptr::null(),
                buffer.as_mut_ptr() as *mut c_char,
                buffer.len(),
            )
        };
        buffer.truncate(len);
        let text = String::from_utf8(buffer)
            .map_err(|_| format!("{}: description is not UTF-8", self.name))?;
        match text.strip_prefix("error: ") {
            Some(e) => Err(format!("{}: {e}", self.name)),
            None => Ok(text),
        }
    }

    pub fn variable_docs(&self) -> Result<String, String> {
        self.text(b"quadfmu_variable_docs")
    }

    fn described(&self) -> Result<model_description::read::ModelDescription, String> {
        model_description::read::parse(&self.model_description()?)
            .map_err(|e| format!("{}: {e}", self.name))
    }

    pub fn model_identifier(&self) -> Result<String, String> {
        self.described()?
            .co_simulation
            .map(|cs| cs.model_identifier)
            .ok_or_else(|| format!("{}: the description has no CoSimulation element", self.name))
    }

    pub fn model_name(&self) -> Result<String, String> {
        Ok(self.described()?.model_name)
    }
}
