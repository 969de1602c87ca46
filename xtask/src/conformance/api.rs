//! The FMU's binary, opened as the project's importer opens it: `trrex::fmi::binding::Fmi2Api`
//! (`dlopen` of `binaries/linux64/<id>.so`, all 34 FMI 2.0 co-simulation functions resolved as
//! raw pointers, so the checks can make deliberately illegal calls).

use std::path::Path;

pub use trrex::fmi::binding::Fmi2Api as Api;

/// Opens `so` and resolves the 34 functions (a missing one fails the load, as in FMPy).
pub fn load(so: &Path) -> anyhow::Result<Api> {
    // SAFETY: loading the FMU runs its initialisers; that is what the suite tests.
    unsafe { Api::load(so) }.map_err(|e| anyhow::anyhow!("{e}"))
}
