// Climbing a 25 degree slope at 2.5 km/h (paper §5.2.1, Table 2): level run-up, the ramp, the
// plateau. Other grades: --param slope=<rad> (15 deg = 0.2618, 20 deg = 0.3491).
//
// Speed 7 rad/s (0.69 m/s). The script reports the mean sprocket torque while the whole
// vehicle is on the ramp, the pitch there, and stops if the vehicle tips over.
//
//   trrex run scripts/tracked/climb.rhai --fmu target/fmu/tracked.fmu --stop-time 16 --step 0.01

fn parameters() {
    #{ terrain: 1, slope: rad(25.0), feature_x: 3.0, feature_length: 6.0 }
}

fn settings() { #{ omega: 7.0, ramp_up: 1.0, ramp_x: 3.0, ramp_length: 6.0, margin: 1.2 } }

fn init(sim) {
    this.sum = 0.0;
    this.n = 0;
    this.pitch = 0.0;
    sim.set("speed_control", true);
}

fn on_step(sim) {
    let s = settings();
    let w = s.omega * min(1.0, sim.time / s.ramp_up);
    sim.set("sprocket_left", w);
    sim.set("sprocket_right", w);
    let slope = sim.get("slope");
    // Distance of the centre of mass along the ramp from its foot.
    let along = (sim.get("x") - s.ramp_x) / cos(slope);
    if along > s.margin && along < s.ramp_length - s.margin {
        this.sum += (sim.get("left.torque") + sim.get("right.torque")) / 2.0;
        this.pitch += sim.get("pitch");
        this.n += 1;
    }
    if sim.get("tipped") { sim.stop("tipped over"); }
}

fn finish(sim) {
    if this.n > 0 {
        sim.log(`on the ramp: torque ${this.sum / this.n} N m, pitch ${deg(this.pitch / this.n)} deg`);
    }
}
