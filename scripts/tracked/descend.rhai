// Descending a 25 degree slope at 2.5 km/h (paper §5.2.2): level, down the ramp, level again.
// The speed servo holds 7 rad/s; on the slope the sprocket torque turns negative (braking).
//
//   trrex run scripts/tracked/descend.rhai --fmu target/fmu/tracked.fmu --stop-time 16 --step 0.01

fn parameters() {
    #{ terrain: 1, slope: rad(-25.0), feature_x: 3.0, feature_length: 6.0 }
}

fn init(sim) {
    this.min_torque = 0.0;
    sim.set("speed_control", true);
}

fn on_step(sim) {
    let w = 7.0 * min(1.0, sim.time / 1.0);
    sim.set("sprocket_left", w);
    sim.set("sprocket_right", w);
    let t = (sim.get("left.torque") + sim.get("right.torque")) / 2.0;
    if t < this.min_torque { this.min_torque = t; }
    if sim.get("tipped") { sim.stop("tipped over"); }
}

fn finish(sim) {
    sim.log(`strongest braking torque ${this.min_torque} N m; end z ${sim.get("z")} m`);
}
