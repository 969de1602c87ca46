// Mission of parametric study II (dissertation §4.4.2, `sphere_deflection.toml`): the sphere
// starts at rest at the top of the slope (beta < 0: the terrain falls toward +x), standing on
// its chassis band with the chassis plane normal to the terrain and x_B pointing up the slope
// (the study's pose parameters), and rolls down under gravity. Leg 5 opens at t = 0 and closes
// at `close_s` (the study searches the latest close that keeps the leg off the ground: "closed
// just in time"). The lateral deflection of the chassis centre's path is read when the sphere
// has rolled `run_out` m down the slope: `this.deflection_m`, positive to the right of the
// downhill direction (−y); `this.path`, the path every 0.1 s for the study's plots.

fn init(sim) {
    this.close = case_values().close_s;       // s
    this.run_out = 10.0;                      // m down the slope
    this.closed = false;
    this.step = 0;
    this.deflection_m = ();
    this.path = "0 0";                        // "x y;x y;…" every 0.1 s, m (for the plots)
    sim.set("leg[5].cmd", 1.0);
}

fn on_step(sim) {
    if !this.closed && sim.time >= this.close {
        sim.set("leg[5].cmd", 0.0);
        this.closed = true;
    }
    this.step += 1;
    if this.step % 10 == 0 {
        this.path += `;${sim.get("x")} ${sim.get("y")}`;
    }
    if sim.get("interference") {
        sim.stop(`leg ${sim.get("interference_leg")} hit the ground`);
    } else if sim.get("x") >= this.run_out {
        this.deflection_m = -sim.get("y");
        sim.stop(`${this.run_out} m down the slope, ${this.deflection_m} m to the right`);
    }
}
