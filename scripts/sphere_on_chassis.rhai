// Dissertation case study II (§4.3.2): the same rover on sand (Table 4.3: Crr 0.1), where
// end-over-end rolling stalls, rolls on its chassis instead: the chassis plane stands vertical
// and the FMU's built-in gait opens the leg pairs on either side of it symmetrically, (1,4),
// (2,3), (8,7), (5,6). It settles to a steady mean speed (dissertation: about 0.45 m/s) and halts
// soon after the legs stop at 20 s. Set `gait: 1` here to see end-over-end stall on this sand.
//
// Run:  trrex run scripts/sphere_on_chassis.rhai --fmu target/fmu/trrex.fmu --stop-time 25 \
//         --out case2.csv --plot case2.svg

fn parameters() {
    #{
        gait: 2,                                  // on the chassis, from its case-study pose
        g: 3.711, Crr: 0.1, mu_s: 0.15, mu_k: 0.12, beta: 0.0,    // Table 4.3
    }
}

fn init(sim) {
    this.t_end = 20.0;      // s of actuation
    this.sum = 0.0;         // for the mean speed from 5 s on
    this.n = 0;
    sim.set("actuate", true);
    sim.enter("ACTUATE");
}

fn on_step(sim) {
    if sim.in_mode("ACTUATE") {
        if sim.after(5.0) {
            this.sum += sim.get("speed");
            this.n += 1;
        }
        if sim.after(this.t_end) {
            sim.set("actuate", false);
            sim.enter("COAST");
            sim.log(`mean speed 5-20 s: ${this.sum / this.n} m/s`);
        }
    }
    if sim.in_mode("COAST") && sim.get("speed") < 0.01 && sim.enter("HALTED") {
        sim.log(`halted ${sim.time - this.t_end} s after the legs stopped`);
    }
    if sim.rising("interference", sim.get("interference")) {
        sim.stop(`ground interference (leg ${sim.get("interference_leg")}) at t = ${sim.time} s`);
    }
    if sim.rising("stalled", sim.get("stalled")) {
        sim.stop(`stalled at t = ${sim.time} s`);
    }
}

fn finish(sim) {
    sim.log(`mission: x ${sim.get("x")} m, distance ${sim.get("distance")} m, mode ${sim.mode}`);
}
