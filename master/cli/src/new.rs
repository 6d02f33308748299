//! `quadfmu new controller NAME`: the library call, what was written, what to run next.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::anyhow;

use crate::{Failure, NewControllerArgs, Outcome, files, say};

/// The checkout the Rust template depends on: `--quadfmu`, else one in or above the
/// working directory or the binary, else the one this binary was built from.
fn checkout(args: &NewControllerArgs) -> Result<PathBuf, Failure> {
    if let Some(dir) = &args.quadfmu {
        return Ok(dir.clone());
    }
    let built_from = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    files::search_starts()
        .iter()
        .flat_map(|p| p.ancestors())
        .map(Path::to_path_buf)
        .chain([built_from])
        .find(|d| scaffold::is_checkout(d))
        .map(|d| std::fs::canonicalize(&d).unwrap_or(d))
        .ok_or_else(|| {
            Failure::usage(anyhow!(
                "the Rust template depends on quadfmu's crates by path, and no quadfmu checkout \
                 is in or above the working directory or the binary: give --quadfmu CHECKOUT \
                 (or --python)"
            ))
        })
}

pub fn command(args: NewControllerArgs) -> Outcome {
    scaffold::check_name(&args.name).map_err(Failure::usage)?;
    if let Some(t) = registry::models()
        .iter()
        .map(|m| &m.name)
        .find(|t| t.eq_ignore_ascii_case(&args.name))
    {
        return Err(Failure::usage(anyhow!(
            "{} is the name of one of quadfmu's own models ({t}): choose another, so that \
             `quadfmu compare` tells them apart",
            args.name
        )));
    }
    let language = if args.python {
        let quadfmu =
            std::env::current_exe().map_err(|e| anyhow!("cannot find this program's path: {e}"))?;
        scaffold::Language::Python { quadfmu }
    } else {
        scaffold::Language::Rust {
            checkout: checkout(&args)?,
        }
    };
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(&args.name));
    let created = scaffold::controller(&args.name, &dir, &language).map_err(Failure::usage)?;
    for f in &created.files {
        say!("wrote {}", f.display());
    }
    say!("");
    say!("next:");
    for line in &created.next {
        say!("  {line}");
    }
    Ok(ExitCode::SUCCESS)
}
