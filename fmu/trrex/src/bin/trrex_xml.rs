//! Prints modelDescription.xml of trrex.fmu (used by `cargo xtask fmu`).

fn main() {
    print!("{}", trrex_rover::model_description_xml());
}
