//! With feature `importer`: compiles the importer's C side of the FMI callbacks (the
//! C-variadic logger cannot be defined in stable Rust; see csrc/fmi2_callbacks.c). Without it
//! (every FMU binary) nothing is compiled or linked.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    #[cfg(feature = "importer")]
    {
        println!("cargo:rerun-if-changed=csrc/fmi2_callbacks.c");
        cc::Build::new()
            .file("csrc/fmi2_callbacks.c")
            .warnings(true)
            .compile("trrex_fmi2_callbacks");
    }
}
