//! Prints modelDescription.xml of lunar_rover.fmu (used by `cargo xtask fmu`).

fn main() {
    print!("{}", lunar_rover::model_description_xml());
}
