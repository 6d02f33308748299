//! A Quadrotor FMU of the vehicle a CAD export describes (`quadfmu import`) — its mass, centre of mass,
//! inertia tensor, rotor hubs, arm and rotor inertia as start values, its meshes in
//! `resources/` for the viewer. The binary is the stock Quadrotor's; the vehicle's values
//! go in `resources/parameters.txt` (see fmu::defaults), and the modelDescription is the
//! one that binary generates with them.

mod assembly;
mod simscape;
mod stl;
mod urdf;

use std::ffi::{CString, c_char};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use assembly::Vehicle;

use anyhow::{Error, Result};

/// What an import made: the vehicle's summary, what was assumed, the FMU written.
pub struct Report {
    pub summary: String,
    pub warnings: Vec<String>,
    pub out: PathBuf,
}

/// Reads the CAD export `input` (a .urdf, or a Simscape Multibody .xml) and writes `out`,
/// a Quadrotor FMU of that vehicle named `name`, from the stock Quadrotor FMU `base`.
pub fn import(input: &Path, out: &Path, name: &str, base: &Path) -> Result<Report> {
    let assembly = match input.extension().and_then(|e| e.to_str()) {
        Some("urdf") => urdf::load(input)?,
        Some("xml") => simscape::load(input)?,
        _ => {
            return Err(Error::msg(format!(
                "{}: expected a .urdf or a Simscape Multibody .xml file",
                input.display()
            )));
        }
    };
    let vehicle = assembly
        .vehicle()
        .map_err(|e| Error::msg(format!("{}: {e}", input.display())))?;
    write_fmu(base, out, name, &vehicle)?;
    Ok(Report {
        summary: summary(name, &vehicle),
        warnings: vehicle.warnings.clone(),
        out: out.to_path_buf(),
    })
}

/// `resources/parameters.txt` for the vehicle.
fn parameters(name: &str, v: &Vehicle) -> String {
    let j = &v.inertia;
    let mut s = format!("# {name}: written by quadfmu import\n");
    for (k, x) in [
        ("m", v.mass),
        ("Jx", j[(0, 0)]),
        ("Jy", j[(1, 1)]),
        ("Jz", j[(2, 2)]),
        ("Jxy", j[(0, 1)]),
        ("Jxz", j[(0, 2)]),
        ("Jyz", j[(1, 2)]),
        ("l", v.l),
        ("rotor_inertia", v.rotor_inertia),
    ] {
        s += &format!("{k} = {x:?}\n");
    }
    s
}

fn summary(name: &str, v: &Vehicle) -> String {
    let j = &v.inertia;
    let mut s = format!("{name}\n");
    s += &format!("  mass                {:.6} kg\n", v.mass);
    s += &format!(
        "  centre of mass      ({:.6}, {:.6}, {:.6}) m in the CAD frame\n",
        v.com.x, v.com.y, v.com.z
    );
    s += "  inertia about CoM   [kg·m²]\n";
    for r in 0..3 {
        s += &format!(
            "      {:>12.6e} {:>12.6e} {:>12.6e}\n",
            j[(r, 0)],
            j[(r, 1)],
            j[(r, 2)]
        );
    }
    s += &format!("  arm l               {:.6} m\n", v.l);
    s += &format!(
        "  rotor inertia       {:.6e} kg·m² (about the spin axis)\n",
        v.rotor_inertia
    );
    s += "  rotors              hub (x, y, z) from the CoM [m], spin\n";
    for (i, h) in v.hubs.iter().enumerate() {
        s += &format!(
            "    {}                 ({:+.4}, {:+.4}, {:+.4})  {}\n",
            i + 1,
            h.x,
            h.y,
            h.z,
            if v.spin[i] > 0.0 { "CCW" } else { "CW" }
        );
    }
    s
}

/// The description the Quadrotor binary of `base` generates with `parameters`.
fn description(base: &Path, parameters: &str) -> Result<String> {
    let file = std::fs::File::open(base).map_err(|e| anyhow::anyhow!("{}: {e}", base.display()))?;
    let mut zip = zip::ZipArchive::new(file)
        .map_err(|e| Error::msg(format!("{}: not an FMU: {e}", base.display())))?;
    let dir = tempfile::tempdir().map_err(|e| Error::msg(format!("temporary directory: {e}")))?;
    let lib_path = dir.path().join("Quadrotor.so");
    let mut lib_bytes = Vec::new();
    zip.by_name("binaries/linux64/Quadrotor.so")
        .map_err(|_| {
            Error::msg(format!(
                "{}: no binaries/linux64/Quadrotor.so",
                base.display()
            ))
        })?
        .read_to_end(&mut lib_bytes)
        .map_err(|e| Error::msg(format!("{}: {e}", base.display())))?;
    std::fs::write(&lib_path, &lib_bytes)
        .map_err(|e| anyhow::anyhow!("{}: {e}", &lib_path.display()))?;
    type Describe = unsafe extern "C" fn(*const c_char, *mut c_char, usize) -> usize;
    // SAFETY: the stock Quadrotor library, whose export layer defines this function.
    let lib = unsafe { libloading::Library::new(&lib_path) }
        .map_err(|e| Error::msg(format!("{}: {e}", base.display())))?;
    // SAFETY: the export layer defines the symbol with exactly the `Describe` signature.
    let f: libloading::Symbol<Describe> = unsafe { lib.get(b"quadfmu_model_description_with") }
        .map_err(|_| Error::msg(format!("{} is not a quadfmu Quadrotor FMU", base.display())))?;
    let text = CString::new(parameters).map_err(|_| Error::msg("parameters contain NUL"))?;
    // SAFETY: a NUL-terminated string; a NULL buffer of capacity 0 only asks the length.
    let n = unsafe { f(text.as_ptr(), std::ptr::null_mut(), 0) };
    let mut buffer = vec![0u8; n + 1];
    // SAFETY: the same string; the buffer holds `buffer.len()` writable bytes.
    unsafe {
        f(
            text.as_ptr(),
            buffer.as_mut_ptr() as *mut c_char,
            buffer.len(),
        )
    };
    buffer.truncate(n);
    let xml = String::from_utf8(buffer).map_err(|_| Error::msg("the description is not UTF-8"))?;
    if let Some(why) = xml.strip_prefix("error: ") {
        return Err(Error::msg(format!(
            "the vehicle's values are refused by the plant: {why}"
        )));
    }
    Ok(xml)
}

fn write_fmu(base: &Path, out: &Path, name: &str, v: &Vehicle) -> Result<()> {
    let params = parameters(name, v);
    let xml = description(base, &params)?;
    let partial = out.with_extension("fmu.partial");
    let result = (|| -> std::result::Result<(), String> {
        let src = std::fs::File::open(base).map_err(|e| e.to_string())?;
        let mut zip = zip::ZipArchive::new(src).map_err(|e| e.to_string())?;
        let mut dst =
            zip::ZipWriter::new(std::fs::File::create(&partial).map_err(|e| e.to_string())?);
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        for i in 0..zip.len() {
            let mut entry = zip.by_index(i).map_err(|e| e.to_string())?;
            let entry_name = entry.name().to_string();
            if entry_name == "modelDescription.xml" || entry.is_dir() {
                continue;
            }
            let mut bytes = Vec::new();
            entry.read_to_end(&mut bytes).map_err(|e| e.to_string())?;
            let opts = options.unix_permissions(entry.unix_mode().unwrap_or(0o644));
            dst.start_file(entry_name, opts)
                .map_err(|e| e.to_string())?;
            dst.write_all(&bytes).map_err(|e| e.to_string())?;
        }
        let mut add = |file: &str, bytes: &[u8]| -> std::result::Result<(), String> {
            dst.start_file(file, options).map_err(|e| e.to_string())?;
            dst.write_all(bytes).map_err(|e| e.to_string())
        };
        add("modelDescription.xml", xml.as_bytes())?;
        add("resources/parameters.txt", params.as_bytes())?;
        if !v.body_mesh.is_empty() {
            add("resources/body.stl", &stl::encode(&v.body_mesh))?;
        }
        if !v.rotor_mesh.is_empty() {
            add("resources/rotor.stl", &stl::encode(&v.rotor_mesh))?;
        }
        dst.finish().map_err(|e| e.to_string())?;
        std::fs::rename(&partial, out).map_err(|e| e.to_string())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    result.map_err(|e| Error::msg(format!("{}: {e}", out.display())))
}
