//! Link the cdylib with `-z nodelete`: `dlclose` then never unmaps the library, so nothing the
//! Rust runtime registered (thread-local destructors, panic hooks of threads it saw) can point
//! into unmapped code after an importer unloads the FMU (FMI2-CONFORMANCE item 18).

fn main() {
    println!("cargo:rustc-cdylib-link-arg=-Wl,-z,nodelete");
}
