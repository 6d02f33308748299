//! `quadfmu new controller NAME`: writes a ready project for a drop-in controller,
//! outside quadfmu's tree.
//!
//! - Rust ([`rust`]): a crate with the drop-in ports declared (`shared::ports`), the
//!   `Model` trait implemented with the law in one function, a binary that packages the
//!   library into `NAME.fmu` (`cargo run --release`), a test that flies the seed circle,
//!   a README. quadfmu's crates are path dependencies on the checkout, which builds
//!   offline; the checkout's `Cargo.lock` is copied so crates.io crates resolve to the
//!   versions cargo already has.
//! - Python ([`python`]): a pythonfmu class with the same ports, a test, a README; pythonfmu's
//!   own builder makes the FMU.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// A file of a template: its path in the new project (`NAME` replaced) and its text.
struct File {
    path: &'static str,
    text: &'static str,
}

const RUST: [File; 5] = [
    File {
        path: "Cargo.toml",
        text: include_str!("../templates/rust/Cargo.toml"),
    },
    File {
        path: "README.md",
        text: include_str!("../templates/rust/README.md"),
    },
    File {
        path: "src/lib.rs",
        text: include_str!("../templates/rust/src/lib.rs"),
    },
    File {
        path: "src/main.rs",
        text: include_str!("../templates/rust/src/main.rs"),
    },
    File {
        path: "tests/seed_circle.rs",
        text: include_str!("../templates/rust/tests/seed_circle.rs"),
    },
];

const PYTHON: [File; 3] = [
    File {
        path: "NAME.py",
        text: include_str!("../templates/python/NAME.py"),
    },
    File {
        path: "README.md",
        text: include_str!("../templates/python/README.md"),
    },
    File {
        path: "test_NAME.py",
        text: include_str!("../templates/python/test_NAME.py"),
    },
];

/// What the project is written in, and what it needs from quadfmu.
pub enum Language {
    /// A Rust crate depending on the quadfmu checkout at this path.
    Rust { checkout: PathBuf },
    /// A pythonfmu class; its test runs this `quadfmu` binary.
    Python { quadfmu: PathBuf },
}

/// What was written.
pub struct Created {
    pub dir: PathBuf,
    pub files: Vec<PathBuf>,
    /// The commands that build and test it (for the user to read).
    pub next: Vec<String>,
}

/// Whether `name` can name an FMU (its modelIdentifier, a C identifier), a Rust type and
/// a Python class: a letter, then letters, digits or `_`.
pub fn check_name(name: &str) -> Result<()> {
    let mut chars = name.chars();
    let first_ok = chars.next().is_some_and(|c| c.is_ascii_alphabetic());
    if !first_ok || !chars.all(|c| c.is_ascii_alphanumeric() || c == '_') {
        bail!(
            "\"{name}\" cannot name a controller: it becomes the FMU's model identifier, a \
             Rust type and a Python class, so it must be a letter followed by letters, digits \
             or _ (e.g. MyLaw)"
        );
    }
    Ok(())
}

/// `MyLaw` → `my_law`: the crate's name.
pub fn crate_name(name: &str) -> String {
    let mut out = String::new();
    let chars: Vec<char> = name.chars().collect();
    for (i, &c) in chars.iter().enumerate() {
        let boundary = i > 0
            && c.is_ascii_uppercase()
            && (chars[i - 1].is_ascii_lowercase()
                || chars[i - 1].is_ascii_digit()
                || chars.get(i + 1).is_some_and(|n| n.is_ascii_lowercase()));
        if boundary && !out.ends_with('_') {
            out.push('_');
        }
        out.push(c.to_ascii_lowercase());
    }
    out
}

/// Whether `dir` holds quadfmu's crates (the export layer and the controllers' ports).
pub fn is_checkout(dir: &Path) -> bool {
    [
        "fmu/Cargo.toml",
        "controller/shared/Cargo.toml",
        "packaging/Cargo.toml",
    ]
    .iter()
    .all(|f| dir.join(f).is_file())
}

/// Writes the project of controller `name` into `dir` (created; refused when it exists
/// and is not empty, so nothing is overwritten).
pub fn controller(name: &str, dir: &Path, language: &Language) -> Result<Created> {
    check_name(name)?;
    if dir.exists() {
        let empty = dir.is_dir()
            && std::fs::read_dir(dir)
                .with_context(|| dir.display().to_string())?
                .next()
                .is_none();
        if !empty {
            bail!(
                "{} exists and is not an empty folder: give --out a new one",
                dir.display()
            );
        }
    }
    let krate = crate_name(name);
    let (files, substitutions): (&[File], Vec<(&str, String)>) = match language {
        Language::Rust { checkout } => {
            if !is_checkout(checkout) {
                bail!(
                    "{} is not a quadfmu checkout (no fmu/, controller/shared/, packaging/ crates)",
                    checkout.display()
                );
            }
            let checkout =
                std::path::absolute(checkout).with_context(|| checkout.display().to_string())?;
            (
                &RUST,
                vec![
                    ("{{NAME}}", name.to_string()),
                    ("{{CRATE}}", krate.clone()),
                    ("{{QUADFMU}}", path_text(&checkout)?),
                ],
            )
        }
        Language::Python { quadfmu } => (
            &PYTHON,
            vec![
                ("{{NAME}}", name.to_string()),
                ("{{QUADFMU_BIN}}", path_text(quadfmu)?),
            ],
        ),
    };
    let mut written = Vec::new();
    for f in files {
        let path = dir.join(f.path.replace("NAME", name));
        let mut text = f.text.to_string();
        for (from, to) in &substitutions {
            text = text.replace(from, to);
        }
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).with_context(|| parent.display().to_string())?;
        }
        std::fs::write(&path, text).with_context(|| path.display().to_string())?;
        written.push(path);
    }
    let next = match language {
        Language::Rust { checkout } => {
            // The checkout's versions of the crates.io dependencies: cargo has them, offline.
            let lock = checkout.join("Cargo.lock");
            if lock.is_file() {
                let to = dir.join("Cargo.lock");
                std::fs::copy(&lock, &to)
                    .with_context(|| format!("copying {} to {}", lock.display(), to.display()))?;
                written.push(to);
            }
            vec![
                format!("cd {}", dir.display()),
                format!("cargo run --release      # writes {name}.fmu"),
                "cargo test --release     # flies the seed circle".to_string(),
                format!("quadfmu compare --controller {name}.fmu"),
            ]
        }
        Language::Python { .. } => vec![
            format!("cd {}", dir.display()),
            format!("python -m pythonfmu build -f {name}.py    # writes {name}.fmu"),
            format!("python -m pytest -q test_{name}.py        # flies the seed circle"),
            format!("quadfmu compare --controller {name}.fmu"),
        ],
    };
    Ok(Created {
        dir: dir.to_path_buf(),
        files: written,
        next,
    })
}

/// A path as text for a Cargo.toml or a Python string (both take `/` and no `"`).
fn path_text(path: &Path) -> Result<String> {
    let text = path
        .to_str()
        .with_context(|| format!("{}: not UTF-8", path.display()))?;
    if text.contains(['"', '\\', '\n']) {
        bail!("{text}: a path with \", \\ or a line break cannot go into the templates");
    }
    Ok(text.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_become_identifiers_and_crates() {
        assert_eq!(crate_name("MyLaw"), "my_law");
        assert_eq!(crate_name("PIDv2"), "pi_dv2");
        assert_eq!(crate_name("Lqr"), "lqr");
        assert_eq!(crate_name("my_law"), "my_law");
        assert!(check_name("MyLaw").is_ok());
        for bad in ["", "2fast", "my-law", "my law", "Läw"] {
            assert!(check_name(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn a_project_is_written_once_with_every_placeholder_filled() {
        let dir = tempfile::tempdir().unwrap();
        let checkout = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let out = dir.path().join("MyLaw");
        let rust = Language::Rust {
            checkout: checkout.clone(),
        };
        let made = controller("MyLaw", &out, &rust).unwrap();
        assert!(made.files.iter().any(|f| f.ends_with("Cargo.lock")));
        for f in &made.files {
            let text = std::fs::read_to_string(f).unwrap();
            assert!(
                !text.contains("{{"),
                "{}: a placeholder is left",
                f.display()
            );
        }
        let lib = std::fs::read_to_string(out.join("src/lib.rs")).unwrap();
        assert!(lib.contains("pub struct MyLaw {") && lib.contains("fmu::export_fmu!(MyLaw);"));
        let again = controller("MyLaw", &out, &rust).err().unwrap().to_string();
        assert!(again.contains("is not an empty folder"), "{again}");

        let py = dir.path().join("py");
        let python = Language::Python {
            quadfmu: "/usr/bin/quadfmu".into(),
        };
        controller("MyLaw", &py, &python).unwrap();
        let class = std::fs::read_to_string(py.join("MyLaw.py")).unwrap();
        assert!(class.contains("class MyLaw(Fmi2Slave):"));
        assert!(py.join("test_MyLaw.py").is_file());

        let not = controller(
            "X",
            &dir.path().join("x"),
            &Language::Rust {
                checkout: dir.path().into(),
            },
        );
        assert!(
            not.err()
                .unwrap()
                .to_string()
                .contains("not a quadfmu checkout")
        );
    }
}
