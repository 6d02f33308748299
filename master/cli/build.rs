//! Embeds the bundled seed scenario (target/fmu/CircleTracking.ssp) and the stock
//! Quadrotor FMU (for `quadfmu import`) in the binary when they have been built
//! (`make fmus`), so that a `quadfmu` copied anywhere still has them. `$QUADFMU_FMU_DIR`
//! points elsewhere than target/fmu.

use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap()).join("../..");
    let dir = std::env::var_os("QUADFMU_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target/fmu"));
    println!("cargo:rerun-if-env-changed=QUADFMU_FMU_DIR");
    let mut code = String::new();
    for (constant, file) in [
        ("SYSTEM", "CircleTracking.ssp"),
        ("QUADROTOR", "Quadrotor.fmu"),
    ] {
        let path = dir.join(file);
        // Before `make fmus` has built it, its folder if that exists (`make test` creates
        // it before its first build): a path that does not exist reruns this at every
        // build and relinks quadfmu; the folder changes when the file appears in it.
        let watched = if path.exists() || !dir.is_dir() {
            &path
        } else {
            &dir
        };
        println!("cargo:rerun-if-changed={}", watched.display());
        if path.is_file() {
            let path = path.canonicalize().unwrap();
            code += &format!(
                "pub static {constant}: Option<&[u8]> = Some(include_bytes!({:?}));\n",
                path.display().to_string()
            );
        } else {
            code += &format!("pub static {constant}: Option<&[u8]> = None;\n");
        }
    }
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap()).join("embedded.rs");
    std::fs::write(out, code).unwrap();
}
