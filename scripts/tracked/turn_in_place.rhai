// Turning in place to the left (paper §5.3): right track forward, left track backward, both at
// 7 rad/s (2.5 km/h), the turning radius of each track B/2. The script reports the mean
// sprocket torques and the yaw rate in the steady turn: the right (outer, more loaded) track
// drives forward, the left one backward.
//
//   trrex run scripts/tracked/turn_in_place.rhai --fmu target/fmu/tracked.fmu --stop-time 6 --step 0.01

fn parameters() { #{ terrain: 0, slope: 0.0, bank: 0.0 } }

fn init(sim) {
    this.tl = 0.0;
    this.tr = 0.0;
    this.n = 0;
    sim.set("speed_control", true);
}

fn on_step(sim) {
    let w = 7.0 * min(1.0, sim.time / 0.5);
    sim.set("sprocket_left", -w);
    sim.set("sprocket_right", w);
    if sim.time >= 2.0 {
        this.tl += sim.get("left.torque");
        this.tr += sim.get("right.torque");
        this.n += 1;
    }
}

fn finish(sim) {
    if this.n > 0 {
        sim.log(`left ${this.tl / this.n} N m, right ${this.tr / this.n} N m, yaw rate ${sim.get("wz")} rad/s`);
    }
}
