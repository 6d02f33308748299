//! `cargo run --release`: packages the library cargo has just built with this program
//! (`lib{{CRATE}}.so`) as `{{NAME}}.fmu` in the crate's folder, or in the folder given
//! as the first argument. The library writes its own modelDescription.xml.

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")));
    match package(out) {
        Ok(path) => {
            println!("{}", path.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{{CRATE}}-fmu: {e}");
            ExitCode::FAILURE
        }
    }
}

fn package(out: PathBuf) -> Result<PathBuf, String> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this program: {e}"))?;
    let name = format!("lib{{CRATE}}.{}", std::env::consts::DLL_EXTENSION);
    // Beside this program after `cargo run` or `cargo build`; in deps/ after `cargo test`.
    let library = [exe.with_file_name(&name), exe.with_file_name("deps").join(&name)]
        .into_iter()
        .find(|p| p.is_file())
        .ok_or_else(|| format!("{name} is not beside {}: build it first", exe.display()))?;
    let model = packaging::library::ModelLibrary::open(&library)?;
    let xml = model.model_description()?;
    let identifier = model.model_identifier()?;
    let binary = std::fs::read(&library).map_err(|e| format!("{}: {e}", library.display()))?;
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let path = out.join(format!("{identifier}.fmu"));
    let binaries = [packaging::archive::Binary {
        platform: packaging::archive::PLATFORM,
        extension: std::env::consts::DLL_EXTENSION,
        bytes: &binary,
    }];
    packaging::archive::write_fmu(&path, &xml, &identifier, &binaries, &[])?;
    Ok(path)
}
