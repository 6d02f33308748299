//! Packaging: `.fmu` archives from the model libraries, and SSP 1.0 systems that wire
//! FMUs by equal variable names. The `quadfmu-package` binary is a thin layer over it;
//! `quadfmu compare` builds its systems with [`ssp`].

pub mod archive;
pub mod fmu_info;
pub mod library;
pub mod ssp;
pub mod variant;
pub mod wiring;
