// The same mission as cylinder_actuated_rolling.rhai (SPEC §1 case 4: leg design B on Surface 1,
// actuation 5 s → 15 s, dynamic ranges with Ω_L = 4π rad/s, then coasting), but with the FMU's
// built-in controller (controller = 2) doing the leg events, located in time inside the FMU.
// The script only schedules the actuation (input `actuate`) and watches the failure flags,
// ending the run early on a stall or ground interference.
//
// Run:  trrex run scripts/cylinder_builtin_controller.rhai --fmu target/fmu/trrex_cylinder.fmu \
//         --stop-time 25
// Comparing its results with cylinder_actuated_rolling.rhai checks the script's controller
// against the FMU's (tests/tests/mission.rs does).

fn parameters() {
    #{
        controller: 2,                                      // built-in, dynamic ranges
        OmegaL: 4.0 * PI(),                                 // rad/s, limiting speed (case 4)
        lx: 0.2419, ly: 0.0500, mL: 1.4240, IzC: 0.0137,    // leg design B (paper Table 2)
        g: 9.81, Crr: 0.0035, mu_s: 0.5, beta: 0.0,         // Surface 1, terrazzo (Table 4)
    }
}

fn init(sim) {
    this.t_start = 5.0;     // s
    this.t_end = 15.0;      // s
    sim.set("actuate", false);
    sim.enter("REST");
}

fn on_step(sim) {
    if sim.in_mode("REST") && sim.after(this.t_start) {
        sim.set("actuate", true);
        sim.enter("ACTUATE");
    }
    if sim.in_mode("ACTUATE") && sim.after(this.t_end) {
        sim.set("actuate", false);
        sim.enter("COAST");
    }
    if sim.rising("interference", sim.get("interference")) {
        sim.stop(`ground interference at t = ${sim.time} s`);
    }
    if sim.rising("stalled", sim.get("stalled")) {
        sim.stop(`stalled at t = ${sim.time} s`);
    }
}

fn finish(sim) {
    sim.log(`mission: mode ${sim.mode}, distance ${sim.get("x")} m`);
}
