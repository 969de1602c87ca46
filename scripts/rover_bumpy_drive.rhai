// Roving across rough ground (dissertation ch. 2, "Active suspension"; "Gaits and steering"):
// trrex.fmu starts roving (initial_mode = 1) on a bumpy track, stands until it has settled,
// drives across the bumps with the load-equalising suspension on, turns left with the hip
// once past the bumps, then crabs sideways and stops. Every switch is decided here from the
// FMU's outputs (settled, distance, heading, sideways offset), none by a timetable. The script
// logs each phase and the lightest and heaviest wheel load met while driving the bumps.
//
// Run:  trrex run scripts/rover_bumpy_drive.rhai --fmu target/fmu/trrex.fmu --stop-time 60 \
//         --out rover.csv --plot rover.svg
// Try `--param ground_height=0.03` (rougher), or set "suspension" false below to compare.

fn parameters() {
    #{ initial_mode: 1, ground: 1, ground_height: 0.02, ground_length: 1.6, ground_start: 1.0 }
}

fn init(sim) {
    this.speed = 0.3;                       // m/s on the bumps
    this.still = 0.0;                       // s the rover has stood still
    this.min_load = 1e9;
    this.max_load = 0.0;
    this.crab_from = 0.0;
    sim.set("suspension", true);
    sim.enter("SETTLING");
}

fn loads(sim) {
    let lo = 1e9;
    let hi = 0.0;
    for k in 1..7 {
        let f = sim.get(`wheel[${k}].load`);
        if f < lo { lo = f; }
        if f > hi { hi = f; }
    }
    [lo, hi]
}

fn on_step(sim) {
    if sim.in_mode("SETTLING") {
        // Standing: the legs level the loads; go once the rover has been still for 1 s.
        this.still = if sim.get("speed") < 1e-3 { this.still + sim.dt } else { 0.0 };
        if this.still >= 1.0 {
            sim.set("drive_speed", this.speed);
            sim.enter("BUMPS");
        }
    } else if sim.in_mode("BUMPS") {
        let lh = loads(sim);
        if sim.get("x") > 1.0 {
            if lh[0] < this.min_load { this.min_load = lh[0]; }
            if lh[1] > this.max_load { this.max_load = lh[1]; }
        }
        if sim.get("x") > 7.0 {
            sim.log(`across the bumps: wheel loads between ${this.min_load} and ${this.max_load} N`);
            sim.set("hip_yaw", 0.3);
            sim.enter("TURNING");
        }
    } else if sim.in_mode("TURNING") {
        if sim.get("heading") > 0.5 {
            sim.set("hip_yaw", 0.0);
            sim.set("crab_angle", 1.2);     // wheels turned 69° left: sideways
            this.crab_from = sim.get("y");
            sim.enter("CRABBING");
        }
    } else if sim.in_mode("CRABBING") {
        if sim.get("y") - this.crab_from > 2.0 {
            sim.set("drive_speed", 0.0);
            sim.enter("STOPPING");
        }
    } else if sim.in_mode("STOPPING") {
        if sim.get("speed") < 0.01 {
            sim.enter("STOPPED");
            sim.stop(`stopped at x ${sim.get("x")} m, y ${sim.get("y")} m after ${sim.get("distance")} m`);
        }
    }
}

fn finish(sim) {
    sim.log(`mission end: mode ${sim.get("mode")}, phase ${sim.mode}, loads on the bumps ${this.min_load} .. ${this.max_load} N`);
}
