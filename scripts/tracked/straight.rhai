// Straight driving on level ground at 3.6 km/h (tracked support-equipment paper §5.1, Table 1).
//
// Both sprockets accelerate at the rate the driving theory allows for (inertial resistance
// j g = 0.02 g: 0.196 m/s2 at the track) to 10.1 rad/s (0.99 m/s with r = 99 mm), then hold.
// The script reports the largest sprocket torque while accelerating (the paper's Table 1
// compares it with T1 = F1 r / 2, F1 including the inertial allowance) and the mean torque in
// steady driving (compare with the steady estimate, without the allowance).
//
//   trrex run scripts/tracked/straight.rhai --fmu target/fmu/tracked.fmu --stop-time 15 --step 0.01

fn parameters() { #{ terrain: 0, slope: 0.0, bank: 0.0 } }

fn settings() {
    #{ omega: 10.1, accel: 0.02 * 9.8, radius: 0.099, steady_from: 8.0 }
}

fn init(sim) {
    this.peak = 0.0;
    this.sum = 0.0;
    this.n = 0;
    sim.set("speed_control", true);
}

fn on_step(sim) {
    let s = settings();
    let w = min(s.omega, s.accel / s.radius * sim.time);
    sim.set("sprocket_left", w);
    sim.set("sprocket_right", w);
    let t = (sim.get("left.torque") + sim.get("right.torque")) / 2.0;
    // After the first half second (the vehicle settles on the ground), while accelerating.
    if sim.time > 0.5 && w < s.omega && t > this.peak { this.peak = t; }
    if sim.time >= s.steady_from { this.sum += t; this.n += 1; }
}

fn finish(sim) {
    sim.log(`peak torque while accelerating ${this.peak} N m`);
    if this.n > 0 { sim.log(`steady torque ${this.sum / this.n} N m at ${sim.get("forward_speed")} m/s`); }
}
