// Crossing a 300 mm step at 2.5 km/h (paper §5.4.1): the guide wheel meets the step face, the
// track climbs it, the vehicle tips over the edge onto the top.
//
//   trrex run scripts/tracked/step.rhai --fmu target/fmu/tracked.fmu --stop-time 15 --step 0.01

fn parameters() { #{ terrain: 2, feature_x: 2.0, feature_height: 0.3 } }

fn init(sim) {
    this.crossed = false;
    sim.set("speed_control", true);
}

fn on_step(sim) {
    let w = 7.0 * min(1.0, sim.time / 1.0);
    sim.set("sprocket_left", w);
    sim.set("sprocket_right", w);
    // On top: the centre of mass well past the edge and its height on the top face.
    if !this.crossed && sim.get("x") > sim.get("feature_x") + 1.0
        && sim.get("z") > sim.get("feature_height") + 0.15 {
        this.crossed = true;
        sim.log("on top of the step");
    }
    if sim.get("tipped") { sim.stop("tipped over"); }
}

fn finish(sim) {
    sim.log(`crossed: ${this.crossed}; x ${sim.get("x")} m, z ${sim.get("z")} m`);
}
