//! The design reference mission drivers of `trrex_models::lunar::merit` on the real rovers:
//! a DRM1 run's energy balance closes, and a DRM3 circle is driven once round.
//!
//! CI cost: about 60 s of simulated driving in all (a few seconds of CPU in release).

use std::f64::consts::PI;
use trrex_models::lunar::drm;
use trrex_models::lunar::merit::{self, Mission};

/// Motor work = kinetic + potential + stored energy gained + energy dissipated, over a whole
/// DRM1 driver run (flat, 30° climb, plateau, 35° descent, run-out), within 1 % of the work.
#[test]
fn a_whole_drm1_run_closes_its_energy_balance() {
    let r = merit::run("RB", Mission::Drm1, 1.0).unwrap();
    assert!(r.completed(), "{:?}", r.outcome);
    let last = r.samples.last().unwrap();
    assert!(last.position[0] >= drm::drm1_vertices()[4].0, "{last:?}");
    // It went up the 30° climb nose up (REP-103 pitch negative) and down the 35° descent.
    let (lowest, highest) = r.samples.iter().fold((0.0f64, 0.0f64), |(lo, hi), s| {
        (lo.min(s.attitude[1]), hi.max(s.attitude[1]))
    });
    assert!(
        lowest.to_degrees() < -20.0 && highest.to_degrees() > 20.0,
        "pitch range {:.1}° … {:.1}°",
        lowest.to_degrees(),
        highest.to_degrees()
    );
    let e = r.energy;
    eprintln!("RB DRM1 at 1 m/s: {e:?}, residual {:.3} J", e.residual());
    // Net work: the climb's 237 J of height is given back on the descent (the motors brake).
    assert!(e.work > e.gained && e.dissipated > 0.0, "{e:?}");
    // Up 1 m and back down: what is gained at the end is the kinetic energy of driving at
    // 1 m/s (½ m v² = 73 J for RB's 146 kg, and the wheels' spin), not the 237 J of the
    // plateau's height.
    let kinetic = 0.5 * 146.0 * 1.0f64.powi(2);
    assert!(
        e.gained > 0.9 * kinetic && e.gained < 1.2 * kinetic,
        "{e:?}"
    );
    assert!(e.residual().abs() < 0.01 * e.work, "{e:?}");
}

/// RB's explicit steering drives a 6 m circle once round: the driver stops after 360°, the
/// path's fitted radius is the target's (the explicit-steering G_R of the thesis is 1), and
/// the time taken is the circumference of that path at the commanded 1 m/s (5.4 % more was
/// observed: the run starts from rest and the traction law's speed loop is soft).
#[test]
fn a_rocker_bogie_drives_one_drm3_circle() {
    let radius = 6.0;
    let r = merit::run("RB", Mission::Drm3 { radius }, 1.0).unwrap();
    assert!(r.completed(), "{:?}", r.outcome);
    let fitted = r.path_radius();
    let t = r.samples.last().unwrap().t;
    let error = r.radial_error_rms();
    eprintln!(
        "RB on a {radius} m circle: fitted {fitted:.3} m, radial error RMS {error:.3} m, {t:.2} s"
    );
    assert!((fitted / radius - 1.0).abs() < 0.03, "fitted {fitted} m");
    assert!(error < 0.15, "radial error {error} m");
    let expected = 2.0 * PI * fitted / 1.0;
    assert!((t / expected - 1.0).abs() < 0.08, "{t} s for {expected} s");
    assert!(r.mean_power() > 0.0 && r.peak_power() >= r.mean_power());
}
