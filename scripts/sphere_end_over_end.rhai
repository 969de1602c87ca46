// Dissertation case study I (§4.3.1): the spherical TRREx of Table 4.1 on Mars terrain (Table 4.2:
// g 3.711, Crr 0.05, mu_s 0.15, mu_k 0.12, flat) rolls end over end, the FMU's built-in gait
// opening the pairs (1,5), (2,8), (3,7), (4,6) in turn, for 20 s, then coasts. It builds up speed
// along a straight line (y stays 0 to rounding). The FMU's defaults are this case: the script
// sets the gait, schedules `actuate` and watches the failure flags.
//
// Run:  trrex run scripts/sphere_end_over_end.rhai --fmu target/fmu/trrex.fmu --stop-time 25 \
//         --out case1.csv --plot case1.svg          (the plot's first panel is the path, y vs x)

fn parameters() {
    #{
        gait: 1,                                  // end-over-end, from its case-study pose
        g: 3.711, Crr: 0.05, mu_s: 0.15, mu_k: 0.12, beta: 0.0,   // Table 4.2
    }
}

fn init(sim) {
    this.t_end = 20.0;      // s of actuation
    sim.set("actuate", true);
    sim.enter("ACTUATE");
}

fn on_step(sim) {
    if sim.in_mode("ACTUATE") && sim.after(this.t_end) {
        sim.set("actuate", false);
        sim.enter("COAST");
    }
    if sim.rising("interference", sim.get("interference")) {
        sim.stop(`ground interference (leg ${sim.get("interference_leg")}) at t = ${sim.time} s`);
    }
    if sim.rising("stalled", sim.get("stalled")) {
        sim.stop(`stalled at t = ${sim.time} s`);
    }
}

fn finish(sim) {
    sim.log(`mission: x ${sim.get("x")} m, y ${sim.get("y")} m, speed ${sim.get("speed")} m/s, distance ${sim.get("distance")} m`);
}
