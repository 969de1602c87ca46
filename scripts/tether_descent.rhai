// Tethered descent into a crater (dissertation ch. 2, "Exploring craters"): the closed TRREx
// rests at the rim, splits into its two halves with half 1 anchored, winches half 2 down the
// 60° wall to the floor and back up, re-docks and closes into the sphere again. Every switch is
// decided here from the FMU's outputs, none by a timetable. The crater (5 m deep, its level rim
// ending at x = 0) and the rover are trrex.fmu's defaults; try `--param crater_depth=8`.
//
// The line is stiff: a winch that steps its speed lets it go slack and snatch. The script ramps
// every command at 0.1 m/s² and takes up slack slowly before hauling.
//
// Run:  trrex run scripts/tether_descent.rhai --fmu target/fmu/trrex.fmu --stop-time 200 \
//         --out descent.csv --plot descent.svg

fn parameters() {
    #{ x0: 0.0, crater_rim_x: 0.0 }          // the sphere at rest where the level rim ends
}

fn init(sim) {
    this.cruise = 0.2;                      // m/s, the winch's reel-speed limit
    this.ramp = 0.1;                        // m/s², how fast the script changes the reel speed
    this.cmd = 0.1;                         // m/s, paying out at half 2's push-off speed
    this.target = this.cruise;
    this.floor = -sim.get("crater_depth") + 0.5 * sim.get("Ds");   // half 2's centre on the floor
    this.z_prev = 0.0;
    this.still = 0.0;                       // s half 2 has rested on the floor
    this.max_tension = 0.0;
    sim.set("anchor", true);                // half 1 brakes and digs in as the halves part
    sim.set("winch_speed", this.cmd);
    sim.set("mode_request", 4);             // split (refused unless at rest on the rim)
    sim.enter("SPLIT");
}

fn on_step(sim) {
    let tension = sim.get("tether_tension");
    if tension > this.max_tension { this.max_tension = tension; }
    let z2 = sim.get("half[2].z");
    if sim.in_mode("SPLIT") {
        if sim.get("mode") != 4 {
            sim.stop(`the split was refused (mode ${sim.get("mode")}); run with --verbose for the reason`);
            return;
        }
        sim.enter("LOWERING");
    } else if sim.in_mode("LOWERING") {
        // On the floor: at floor height, not moving, the line gone slack behind it.
        let resting = z2 < this.floor + 0.02 && (z2 - this.z_prev).abs() < 1e-5 && tension == 0.0;
        this.still = if resting { this.still + sim.dt } else { 0.0 };
        if this.still >= 0.5 {
            sim.log(`half 2 on the floor: z ${z2} m, ${sim.get("tether_length")} m paid out, peak tension ${this.max_tension} N`);
            this.cmd = 0.0;
            this.target = -0.05;            // take up the slack slowly
            sim.enter("TAKING_UP");
        }
    } else if sim.in_mode("TAKING_UP") {
        if tension > 5.0 {
            this.target = -this.cruise;     // the line carries half 2: haul in
            sim.enter("HAULING");
        }
    } else if sim.in_mode("HAULING") {
        if sim.get("tether_length") < 1.0 { this.target = -0.05; }   // dock gently
        if sim.get("docked") {
            this.cmd = 0.0;
            this.target = 0.0;
            sim.log(`re-docked; the anchor dragged ${sim.get("anchor_drag")} m, peak tension ${this.max_tension} N`);
            sim.enter("DOCKED");
        }
    } else if sim.in_mode("DOCKED") {
        if sim.get("speed") < 0.005 {
            sim.set("anchor", false);
            sim.set("mode_request", 3);     // close into the sphere
            sim.enter("CLOSING");
        }
    } else if sim.in_mode("CLOSING") {
        if sim.get("mode") == 3 {
            sim.enter("CLOSED");
            sim.stop(`closed into the sphere at x ${sim.get("x")} m`);
        } else {
            sim.set("mode_request", 0);     // refused (see --verbose): ask again
            sim.enter("DOCKED");
        }
    }
    // The reel speed moves toward its target at the ramp rate.
    let step = this.ramp * sim.dt;
    let change = this.target - this.cmd;
    if change > step { change = step; }
    if change < -step { change = -step; }
    this.cmd += change;
    sim.set("winch_speed", this.cmd);
    this.z_prev = z2;
}

fn finish(sim) {
    sim.log(`mission end: mode ${sim.get("mode")}, phase ${sim.mode}, peak tension ${this.max_tension} N`);
}
