// Straight driving across a 25 degree side slope at 2.5 km/h (paper §5.2.3). The left side is
// high: the right track, toward which the centre of mass is offset by e, is downhill (the
// worst case, limit 55.65 deg). The slope's pull turns the vehicle downhill; the script holds
// the heading with a proportional correction of the two sprocket speeds (skid steering).
//
//   trrex run scripts/tracked/cross_slope.rhai --fmu target/fmu/tracked.fmu --stop-time 10 --step 0.01

fn parameters() { #{ terrain: 0, slope: 0.0, bank: rad(25.0) } }

fn settings() { #{ omega: 7.0, gain: 8.0, max_trim: 3.0 } }

fn init(sim) {
    this.min_load = 1.0e9;
    this.roll_max = 0.0;
    sim.set("speed_control", true);
}

fn on_step(sim) {
    let s = settings();
    let w = s.omega * min(1.0, sim.time / 1.0);
    // Heading error (rad): positive when turned left; trim the tracks against it.
    let trim = max(-s.max_trim, min(s.max_trim, s.gain * wrap_pi(sim.get("yaw"))));
    sim.set("sprocket_left", w + trim);
    sim.set("sprocket_right", w - trim);
    if sim.time > 1.0 {
        let load = min(sim.get("left.normal_force"), sim.get("right.normal_force"));
        if load < this.min_load { this.min_load = load; }
        if abs(sim.get("roll")) > this.roll_max { this.roll_max = abs(sim.get("roll")); }
    }
    if sim.get("tipped") { sim.stop("tipped over"); }
}

fn finish(sim) {
    sim.log(`least track load ${this.min_load} N, largest roll ${deg(this.roll_max)} deg`);
}
