//! How much the lunar rovers' behaviour depends on the stiction velocity v_s of the DRM
//! regolith (the stiffness that sets the RK4 step; `trrex_models::lunar` docs): each
//! architecture drives 8 s straight at 1 m/s and turns on an 11.5 m circle (χ = 0.3 for skid
//! steering) on flat ground, with v_s = 0.01 m/s at h = 0.4 ms against the shipped
//! v_s = 0.05 m/s at h = 2.5 ms.
//!
//! `cargo run --release -p trrex-models --example lunar_friction_sensitivity`

use std::sync::Arc;
use trrex_models::integrate::dynamic::Rk4Dyn;
use trrex_models::lunar::drive::Drive;
use trrex_models::lunar::{builtin, drm, Rover, ARCHITECTURES, STEP};
use trrex_models::terrain::{Material, PlaneTerrain};

fn run(name: &str, v_s: f64, h: f64, drive: Drive, span: f64) -> (f64, f64, f64, f64) {
    let material = Material {
        v_s,
        v_d: 3.0 * v_s,
        ..drm::regolith()
    };
    let terrain = Arc::new(PlaneTerrain::flat(0.0, material));
    let mut r = Rover::new(builtin(name).unwrap().unwrap(), terrain).unwrap();
    let y0 = r.state_on_ground(0.0, 0.0, 0.0, 0.0, 0.0);
    let mut rk = Rk4Dyn::new(h, 0.0, y0);
    rk.advance(&mut r.system, 1.0).unwrap();
    r.set_drive(&drive);
    rk.advance(&mut r.system, 1.0 + span).unwrap();
    let y = rk.state().1.to_vec();
    r.system.evaluate(1.0 + span, &y);
    let (_, _, yaw) = r.attitude();
    let n = y.len();
    (y[0], y[1], yaw, y[n - 2])
}

fn main() {
    for name in ARCHITECTURES {
        let chi = if name == "RB" || name == "HBD" {
            1.0
        } else {
            0.3
        };
        for (v_s, h) in [(0.01, 4e-4), (drm::STICTION_SPEED, STEP)] {
            let (x, y, _, w) = run(name, v_s, h, Drive::straight(1.0), 8.0);
            let (xt, yt, yaw, _) = run(name, v_s, h, Drive::turn(1.0, 11.5, chi), 8.0);
            // Radius from the chord and the heading change (the circle starts tangent to x).
            let radius = xt.hypot(yt) / (2.0 * (0.5 * yaw).sin().abs().max(1e-9));
            println!(
                "{name:>3} v_s {v_s:.2} m/s h {:.1} ms: straight {x:.3} m (drift {y:+.3} m, motor work {w:.1} J); turn radius {radius:.2} m",
                h * 1e3
            );
        }
    }
}
