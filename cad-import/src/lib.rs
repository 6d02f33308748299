//! A Quadrotor FMU of the vehicle a CAD export describes (`quadfmu import`) — its mass, centre of mass,
//! inertia tensor, rotor hubs, arm and rotor inertia as start values, its meshes in
//! `resources/` for the viewer. The binary is the stock Quadrotor's; the vehicle's values
//! go in `resources/parameters.txt` (see fmu::defaults), and the modelDescription is the
//! one that binary generates with them.

mod assembly;
mod simscape;
mod stl;
mod urdf;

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

/// The vehicle's Quadrotor FMU: the stock one with the vehicle's start values (the
/// binary describes itself with them) and its meshes for the viewer.
fn write_fmu(base: &Path, out: &Path, name: &str, v: &Vehicle) -> Result<()> {
    let params = parameters(name, v);
    let mut meshes = Vec::new();
    if !v.body_mesh.is_empty() {
        meshes.push(("resources/body.stl", stl::encode(&v.body_mesh)));
    }
    if !v.rotor_mesh.is_empty() {
        meshes.push(("resources/rotor.stl", stl::encode(&v.rotor_mesh)));
    }
    packaging::variant::derive(base, &params, &meshes, out)
        .map_err(|e| Error::msg(format!("the vehicle's values for the plant: {e}")))
}
