//! Prints modelDescription.xml of trrex_cylinder.fmu (used by `cargo xtask fmu`).

fn main() {
    print!("{}", trrex_cylinder::model_description_xml());
}
