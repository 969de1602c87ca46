// Mission of the peak-speed study (cylinder_peak_speed.toml): the FMU's built-in leg
// controller (static ranges) actuates from 5 s on; the script reports the peak rolling speed
// before the second leg starts to open (the figure the paper compares for legs A, B, C on
// Surface 2: about 20, 50 and 65 deg/s), and which design/surface it ran (case_values()).

fn parameters() { #{ controller: 1 } }          // 1: static ranges

fn init(sim) {
    this.opened = [false, false, false, false];  // each leg's first opening seen
    this.openings = 0;
    this.peak_before_second_deg_s = 0.0;         // read by the study: script("...")
    this.label = `${case_values().design}/${case_values().surface}`;
}

fn on_step(sim) {
    if sim.after(5.0) && sim.enter("ACTUATING") {
        sim.set("actuate", true);
    }
    for k in 0..4 {
        if !this.opened[k] && sim.get(`leg[${k + 1}].gamma_dot`) > 0.0 {
            this.opened[k] = true;
            this.openings += 1;
        }
    }
    if this.openings < 2 {
        let w = deg(abs(sim.get("omega")));
        if w > this.peak_before_second_deg_s { this.peak_before_second_deg_s = w; }
    }
}
