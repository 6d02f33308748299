//! Embeds the built page (web/dist, from `make viewer`) in the library, so that a
//! `quadfmu` binary copied anywhere serves it. Without a built page the library says so
//! at run time.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            files(&p, out);
        } else {
            out.push(p);
        }
    }
}

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let dist = root.join("web/dist");
    // The folder, which cargo scans whole (the page and its assets). A path that does not
    // exist reruns this at every build and relinks quadfmu: `make test` creates the empty
    // folder before its first build, so that only `make viewer` writing the page does.
    println!("cargo:rerun-if-changed={}", dist.display());
    let mut list = Vec::new();
    files(&dist, &mut list);
    list.sort();
    let mut code = String::from(
        "/// The built page: (path under dist/, bytes).\npub static ASSETS: &[(&str, &[u8])] = &[\n",
    );
    for f in &list {
        let rel = f
            .strip_prefix(&dist)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        let _ = writeln!(
            code,
            "    ({rel:?}, include_bytes!({:?})),",
            f.display().to_string()
        );
    }
    code.push_str("];\n");
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap()).join("assets.rs");
    std::fs::write(out, code).unwrap();
}
