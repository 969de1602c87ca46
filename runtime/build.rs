//! Compiles the C side of the FMI callbacks (the variadic logger cannot be defined in stable
//! Rust; see csrc/fmi2_callbacks.c).

fn main() {
    println!("cargo:rerun-if-changed=csrc/fmi2_callbacks.c");
    cc::Build::new()
        .file("csrc/fmi2_callbacks.c")
        .warnings(true)
        .compile("trrex_fmi2_callbacks");
}
