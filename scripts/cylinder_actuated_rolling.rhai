// Actuated rolling of the cylindrical TRREx with the dynamic-ranges leg controller written in the
// script (paper §2.5, SPEC §1 case 4): leg design B on Surface 1 (terrazzo), legs actuated from
// 5 s to 15 s with limiting speed Ω_L = 4π rad/s, then the rover coasts.
//
// Run:  trrex run scripts/cylinder_actuated_rolling.rhai --fmu target/fmu/trrex_cylinder.fmu \
//         --stop-time 25
// The FMU's built-in controller is off (controller = 0): the script commands leg[j].cmd itself.
//
// The controller is the one of the paper (and of the FMU's built-in controller = 2, which this
// script reproduces at the communication steps): leg j opens when the chassis angle θ passes
// its open angle θ_Oj and closes at θ_Cj = θ_Oj + range_j; with dynamic ranges
// range_j = R·max(0, 1 − |θ̇|/Ω_L), recomputed at each event for every leg but the one whose
// actuation just ended. The angles are the FMU's own setting (parameters open_angle, range),
// so the script and the built-in controller always agree.
//
// Conventions (models/src/cylinder/geometry.rs): θ > 0 rolls toward +x. Hinge j sits 90° further
// round the chassis than hinge j-1, so it reaches the same place a quarter turn earlier: rolling
// forward the legs take turns 1 → 4 → 3 → 2 → 1, and θ_Oj = θ_O1 + 90°·place(j) (mod 2π) with
// place = 0, 3, 2, 1 for legs 1-4.

// Parameters applied to the FMU before it initializes (`trrex run` reads them from here;
// `--param name=value` on the command line overrides them).
fn parameters() {
    #{
        controller: 0,                                      // legs from the leg[j].cmd inputs
        OmegaL: 4.0 * PI(),                                 // rad/s, limiting speed (case 4)
        lx: 0.2419, ly: 0.0500, mL: 1.4240, IzC: 0.0137,    // leg design B (paper Table 2)
        g: 9.81, Crr: 0.0035, mu_s: 0.5, beta: 0.0,         // Surface 1, terrazzo (Table 4)
    }
}

// Mission settings.
fn settings() {
    #{
        t_start: 5.0,              // s, actuation begins
        t_end: 15.0,               // s, actuation ends, all legs close, the rover coasts
        rest_speed: 0.01,          // rad/s, below this while coasting the rover is at rest
    }
}

// Place of leg j (1-based) in the rolling sequence 1, 4, 3, 2: its angles are leg 1's + 90°·place.
fn place(j) {
    (5 - j) % 4
}

// Range of operation θ_C - θ_O at speed |omega| (dynamic ranges: linear to zero at Ω_L).
fn dynamic_range(cfg, omega) {
    let shrink = abs(omega) / cfg.omega_l;
    if shrink >= 1.0 { 0.0 } else { cfg.range * (1.0 - shrink) }
}

// Functions that use the mission state are called as methods, `this.f(...)`, so that `this`
// is bound inside them too.

fn init(sim) {
    let cfg = settings();
    if sim.get("controller") != 0 {
        throw "this mission commands the legs itself: run the FMU with controller = 0";
    }
    if sim.get("direction") != 1 {
        throw "this mission rolls toward +x: run the FMU with direction = 1";
    }
    cfg.open_1 = sim.get("open_angle");     // θ_O1, rad
    cfg.range = sim.get("range");           // R, rad: range of operation at rest
    cfg.omega_l = sim.get("OmegaL");        // Ω_L, rad/s
    this.cfg = cfg;
    this.cmd = [];
    this.open = [];
    this.range = [];
    this.active = [];
    this.phase = [];
    for j in 1..=4 {
        this.cmd.push(`leg[${j}].cmd`);
        this.open.push(wrap_2pi(cfg.open_1 + place(j) * PI() / 2.0));
        this.range.push(dynamic_range(cfg, 0.0));
        this.active.push(false);
        this.phase.push(0.0);
        sim.set(`leg[${j}].cmd`, 0.0);
    }
    this.sequence = [];            // legs in the order they opened
    this.peak_speed = 0.0;         // rad/s
    this.flags = #{ interference: false, slipping: false, stalled: false };
    this.rest_since = -1.0;
    sim.enter("REST");
}

// Events. The controller acts when θ crosses a leg's open angle θ_Oj (the leg opens if its range
// is not zero) or its close angle θ_Cj = θ_Oj + range_j (the leg closes). At an event the ranges
// are recomputed from the current speed, except the range of the leg whose actuation just
// ended (paper §2.5: this avoids jitter). Crossings are found on the sampled θ at each
// communication step; a leg's phase wraps from near 2π to near 0 when θ passes θ_Oj forward.
fn update_ranges(omega, finished) {
    for k in 0..4 {
        if k != finished {
            this.range[k] = dynamic_range(this.cfg, omega);
        }
    }
}

fn command(sim, i, open) {
    sim.set(this.cmd[i], if open { 1.0 } else { 0.0 });
    this.active[i] = open;
    if open {
        this.sequence.push(i + 1);
    }
}

// `starting`: the first actuation step, when a leg already inside its window opens.
fn actuate(sim, theta, omega, starting) {
    for i in 0..4 {
        let phase = wrap_2pi(theta - this.open[i]);
        let crossed_open = this.phase[i] - phase > PI();
        this.phase[i] = phase;
        if this.active[i] {
            if phase >= this.range[i] {
                this.command(sim, i, false);
                this.update_ranges(omega, i);
            }
        } else if crossed_open || starting {
            this.update_ranges(omega, -1);
            if phase < this.range[i] {
                this.command(sim, i, true);
            }
        }
    }
}

fn close_all(sim) {
    for i in 0..4 {
        sim.set(this.cmd[i], 0.0);
        this.active[i] = false;
    }
}

fn watch(sim, flag) {
    let on = sim.get(flag);
    if sim.rising(flag, on) {
        sim.log(`${flag} at theta = ${deg(sim.get("theta"))} deg, x = ${sim.get("x")} m`);
    }
    if on {
        this.flags[flag] = true;
    }
}

fn on_step(sim) {
    let theta = sim.get("theta");
    let omega = sim.get("omega");
    if abs(omega) > this.peak_speed {
        this.peak_speed = abs(omega);
    }
    let starting = sim.in_mode("REST") && sim.after(this.cfg.t_start);
    if starting {
        sim.enter("ACTUATE");
    }
    if sim.in_mode("ACTUATE") && sim.after(this.cfg.t_end) {
        this.close_all(sim);
        sim.enter("COAST");
    }
    if sim.in_mode("ACTUATE") {
        this.actuate(sim, theta, omega, starting);
    }
    this.watch(sim, "interference");
    this.watch(sim, "slipping");
    this.watch(sim, "stalled");
    if sim.in_mode("COAST") {
        if abs(omega) >= this.cfg.rest_speed {
            this.rest_since = -1.0;
        } else if this.rest_since < 0.0 {
            this.rest_since = sim.time;
        } else if sim.time - this.rest_since > 1.0 {
            sim.stop("the rover came to rest after coasting");
        }
    }
}

fn finish(sim) {
    let seq = this.sequence;
    let first = if seq.len() > 12 { seq.extract(0, 12) } else { seq };
    sim.log(`mission: mode ${sim.mode}, distance ${sim.get("x")} m, peak speed ${deg(this.peak_speed)} deg/s`);
    sim.log(`mission: ${seq.len()} leg actuations, first legs ${first}`);
    sim.log(`mission: interference ${this.flags.interference}, slipping ${this.flags.slipping}, stalled ${this.flags.stalled}`);
}
