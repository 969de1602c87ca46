//! Prints modelDescription.xml of tracked.fmu (used by `cargo xtask fmu`).

fn main() {
    print!("{}", tracked::model_description_xml());
}
