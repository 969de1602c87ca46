// Crossing a 300 mm wide gully at 2.3 km/h (paper §5.4.2): the tracks bridge it while the centre
// of mass passes over. The script reports the vertical excursion of the centre of mass (the
// paper saw about 20 mm).
//
//   trrex run scripts/tracked/gully.rhai --fmu target/fmu/tracked.fmu --stop-time 15 --step 0.01

fn parameters() { #{ terrain: 3, feature_x: 2.0, feature_width: 0.3, feature_height: 0.5 } }

fn init(sim) {
    this.z_min = 1.0e9;
    this.z_max = -1.0e9;
    sim.set("speed_control", true);
}

fn on_step(sim) {
    let w = 2.3 / 3.6 / 0.099 * min(1.0, sim.time / 1.0);
    sim.set("sprocket_left", w);
    sim.set("sprocket_right", w);
    if sim.time > 1.5 {
        let z = sim.get("z");
        if z < this.z_min { this.z_min = z; }
        if z > this.z_max { this.z_max = z; }
    }
    if sim.get("tipped") { sim.stop("tipped over"); }
}

fn finish(sim) {
    sim.log(`x ${sim.get("x")} m; centre of mass height varied by ${(this.z_max - this.z_min) * 1000.0} mm`);
}
