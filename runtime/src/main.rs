//! The `trrex` command: see [`trrex::cli`].

fn main() {
    std::process::exit(trrex::cli::main());
}
