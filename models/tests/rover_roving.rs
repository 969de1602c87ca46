//! The roving TRREx (models/src/rover): invariants that catch a wrong sign.

use trrex_models::rover::{Commands, GroundShape, Roving, RovingConfig, RovingOutputs};
use trrex_models::sphere::params::Environment;

/// Case study I's Mars terrain (g 3.711, mu_s 0.15, mu_k 0.12).
fn mars() -> Environment {
    Environment {
        g: 3.711,
        crr: 0.05,
        mu_s: 0.15,
        mu_k: 0.12,
        beta: 0.0,
    }
}

fn rover(ground: GroundShape) -> Roving {
    Roving::new(RovingConfig::new(mars(), ground), 0.0, 0.0, 0.0).unwrap()
}

fn run(r: &mut Roving, until: f64, every: f64, mut each: impl FnMut(&RovingOutputs)) {
    let mut t = r.time();
    while t < until - 1e-12 {
        t = (t + every).min(until);
        r.advance(t).unwrap();
        each(&r.outputs());
    }
}

#[test]
fn standing_still_the_wheel_loads_carry_the_weight() {
    let mut r = rover(GroundShape::Flat);
    run(&mut r, 3.0, 0.05, |_| {});
    let o = r.outputs();
    let sum: f64 = o.wheel_load.iter().sum();
    let w = r.weight();
    println!(
        "loads {:?} sum {sum} weight {w} z {:?}",
        o.wheel_load, o.position
    );
    assert!(
        (sum - w).abs() < 1e-3 * w,
        "loads sum to {sum} N, weight {w} N"
    );
    for (k, f) in o.wheel_load.iter().enumerate() {
        assert!(*f > 0.05 * w, "wheel {} carries only {f} N", k + 1);
    }
    let v = o.velocity.iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!(v < 1e-4, "still moving at {v} m/s");
}

#[test]
fn braked_on_the_flat_it_does_not_drift() {
    for suspension in [false, true] {
        let mut r = rover(GroundShape::Flat);
        r.set_commands(Commands {
            suspension,
            ..Commands::default()
        });
        run(&mut r, 1.0, 0.1, |_| {});
        let a = r.outputs();
        run(&mut r, 6.0, 0.1, |_| {});
        let b = r.outputs();
        let drift = (b.position[0] - a.position[0]).hypot(b.position[1] - a.position[1]);
        println!(
            "suspension {suspension}: drift {drift:e} m, yaw {:e}",
            b.euler[2]
        );
        assert!(
            drift < 1e-6,
            "drifted {drift} m in 5 s (suspension {suspension})"
        );
        assert!(b.euler[2].abs() < 1e-9, "yawed {} rad", b.euler[2]);
    }
}

#[test]
fn without_dissipation_the_energy_is_conserved_and_with_it_the_balance_closes() {
    // Conservative: no contact damping, (almost) no friction, no joint damping; the rover
    // drops from its touching placement and bounces on its leg and contact springs.
    let mut cfg = RovingConfig::new(
        Environment {
            mu_s: 1e-12,
            mu_k: 0.0,
            ..mars()
        },
        GroundShape::Flat,
    );
    cfg.set.ground.damping = 0.0;
    cfg.set.leg.kd = 0.0;
    cfg.set.leg.steer_kd = 0.0;
    cfg.set.hip.damping = 0.0;
    // RK4 damps an undamped 224 rad/s contact mode by ~(hω)⁶/144 per step at the shipped
    // 2.5 ms (6.6e-4 of the swing measured); at 0.5 ms it is 3.9e-5 (the contact onsets'
    // kinks keep RK4 from its fourth order).
    cfg.set.integration.step = 5e-4;
    let mut r = Roving::new(cfg, 0.0, 0.0, 0.0).unwrap();
    let e0 = r.outputs().energy;
    let mut worst: f64 = 0.0;
    let mut swing: f64 = 0.0;
    run(&mut r, 2.0, 0.01, |o| {
        worst = worst.max((o.energy - o.work_in - e0).abs());
        swing = swing.max((o.energy - e0).abs().max(o.work_in.abs()));
        assert!(o.dissipated.abs() < 1e-9, "dissipated {} J", o.dissipated);
    });
    println!("conservative: worst |E - W_in - E0| = {worst:e} J, swing {swing:e} J");
    assert!(swing > 0.1, "the drop exchanges energy ({swing} J)");
    assert!(
        worst < 1e-4 * swing,
        "energy drifted {worst} J (swing {swing} J)"
    );

    // Dissipative, driving over bumps with the suspension: E − E0 = W_in − W_diss.
    let mut r = rover(GroundShape::Flat);
    let e0 = r.outputs().energy;
    r.set_commands(Commands {
        drive_speed: 0.3,
        suspension: true,
        hip_yaw: 0.2,
        hip_pitch: -0.1,
        ..Commands::default()
    });
    let mut worst: f64 = 0.0;
    let mut last = r.outputs();
    run(&mut r, 8.0, 0.05, |o| {
        worst = worst.max((o.energy - e0 - o.work_in + o.dissipated).abs());
        last = *o;
    });
    println!(
        "driving: W_in {} J, W_diss {} J, worst residual {worst:e} J",
        last.work_in, last.dissipated
    );
    assert!(last.dissipated > 1.0);
    assert!(worst < 1e-3 * last.dissipated, "balance off by {worst} J");
}

#[test]
fn driving_straight_is_symmetric_and_the_hip_turns_it_both_ways_alike() {
    let drive = |hip_yaw: f64| {
        let mut r = rover(GroundShape::Flat);
        r.set_commands(Commands {
            drive_speed: 0.3,
            hip_yaw,
            suspension: true,
            ..Commands::default()
        });
        let mut worst_lr: f64 = 0.0;
        run(&mut r, 6.0, 0.05, |o| {
            if hip_yaw == 0.0 {
                for (l, rr) in [(0, 1), (3, 4)] {
                    let (a, b) = (o.wheel_load[l], o.wheel_load[rr]);
                    worst_lr = worst_lr.max((a - b).abs() / a.abs().max(1.0));
                }
            }
        });
        (r.outputs(), worst_lr)
    };
    let (straight, worst_lr) = drive(0.0);
    println!(
        "straight: x {} y {:e} yaw {:e}, worst left/right load mismatch {worst_lr:e}",
        straight.position[0], straight.position[1], straight.euler[2]
    );
    assert!(
        straight.position[0] > 1.0,
        "drove only {} m",
        straight.position[0]
    );
    assert!(straight.position[1].abs() < 1e-9 && straight.euler[2].abs() < 1e-9);
    assert!(worst_lr < 1e-9, "left and right loads differ by {worst_lr}");
    let (left, _) = drive(0.3);
    let (right, _) = drive(-0.3);
    println!(
        "hip +0.3: y {} yaw {}; hip -0.3: y {} yaw {}",
        left.position[1], left.euler[2], right.position[1], right.euler[2]
    );
    assert!(
        left.euler[2] > 0.1 && left.position[1] > 0.05,
        "+hip yaw turns left"
    );
    assert!((left.euler[2] + right.euler[2]).abs() < 1e-6 * left.euler[2].abs());
    assert!((left.position[1] + right.position[1]).abs() < 1e-6 * left.position[1].abs());
    assert!((left.position[0] - right.position[0]).abs() < 1e-6);
}

#[test]
fn the_crab_angle_drives_it_in_that_direction() {
    for crab in [0.5, -0.5, 1.2] {
        let mut r = rover(GroundShape::Flat);
        let start = r.outputs().position;
        r.set_commands(Commands {
            drive_speed: 0.3,
            crab_angle: crab,
            suspension: true,
            ..Commands::default()
        });
        run(&mut r, 2.0, 0.1, |_| {});
        let a = r.outputs();
        // The direction of travel in the body's frame (heading less yaw), sampled once the
        // adapters have turned: the body itself yaws slowly while crabbing (see the report).
        let mut worst: f64 = 0.0;
        run(&mut r, 7.0, 0.1, |o| {
            let rel = o.heading() - o.euler[2];
            worst = worst.max((rel - crab).abs());
        });
        let o = r.outputs();
        let (dx, dy) = (o.position[0] - a.position[0], o.position[1] - a.position[1]);
        println!(
            "crab {crab}: moved ({dx:.3}, {dy:.3}) from ({:.3}, {:.3}), travel in the body frame within {worst:.4} rad of the crab angle, body yaw {:.4} rad",
            start[0], start[1], o.euler[2]
        );
        assert!(dx.hypot(dy) > 1.0, "moved only {} m", dx.hypot(dy));
        assert!(dy * crab > 0.0, "crab {crab} rad moved sideways by {dy} m");
        assert!(
            worst < 0.03,
            "crab {crab} rad drove {worst} rad off it in the body frame"
        );
    }
}

/// The largest and smallest wheel load over a drive across the bumpy track (N).
fn load_spread(suspension: bool) -> (f64, f64) {
    let mut r = rover(GroundShape::bumpy_track());
    r.set_commands(Commands {
        drive_speed: 0.3,
        suspension,
        ..Commands::default()
    });
    let (mut max, mut min) = (0.0f64, f64::INFINITY);
    run(&mut r, 20.0, 0.02, |o| {
        if o.position[0] > 2.0 {
            for f in o.wheel_load {
                max = max.max(f);
                min = min.min(f);
            }
        }
    });
    let x = r.outputs().position[0];
    assert!(
        x > 4.0,
        "crossed the bumps only to x = {x} m (suspension {suspension})"
    );
    (max, min)
}

#[test]
fn the_suspension_spreads_the_load_better_than_fixed_legs_on_a_bumpy_track() {
    let (fixed_max, fixed_min) = load_spread(false);
    let (active_max, active_min) = load_spread(true);
    println!(
        "bumpy track: fixed legs max {fixed_max:.1} N min {fixed_min:.1} N; suspension max {active_max:.1} N min {active_min:.1} N"
    );
    assert!(
        active_max < fixed_max,
        "max load {active_max} N vs fixed {fixed_max} N"
    );
    assert!(
        active_min > fixed_min,
        "min load {active_min} N vs fixed {fixed_min} N"
    );
}

#[test]
fn above_its_slip_limit_the_braked_rover_slides_and_below_it_holds() {
    let mut r = rover(GroundShape::Flat);
    run(&mut r, 3.0, 0.1, |_| {});
    let lim = trrex_models::rover::limits::static_limits(&mut r);
    let deg = f64::to_degrees;
    println!(
        "static limits: uphill tip {:.1} deg, downhill tip {:.1} deg, cross-slope tip {:.1} deg, slip {:.2} deg (centre of mass {:.3} m up)",
        deg(lim.uphill_tip),
        deg(lim.downhill_tip),
        deg(lim.cross_slope_tip),
        deg(lim.slip),
        lim.com_height
    );
    assert!((lim.slip - 0.15f64.atan()).abs() < 1e-12);
    assert!(
        (lim.uphill_tip - lim.downhill_tip).abs() < 1e-3,
        "front and rear alike"
    );
    assert_eq!(
        lim.governing(),
        lim.slip,
        "on mu_s 0.15 it slides before it tips"
    );
    let three = 3f64.to_radians();
    for (grade, slides) in [(lim.slip - three, false), (lim.slip + three, true)] {
        let cfg = RovingConfig::new(mars(), GroundShape::Slope { grade });
        let mut r = Roving::new(cfg, 0.0, 0.0, 0.0).unwrap();
        run(&mut r, 1.0, 0.1, |_| {});
        let a = r.outputs();
        run(&mut r, 5.0, 0.1, |_| {});
        let o = r.outputs();
        let down = (a.position[0] - o.position[0]) / grade.cos();
        let speed = o.velocity.iter().map(|v| v * v).sum::<f64>().sqrt();
        println!(
            "braked on {:.2} deg: slid {down:.4} m down in 4 s, now at {speed:.4} m/s",
            deg(grade)
        );
        if slides {
            assert!(
                down > 1.0 && speed > 0.4,
                "it should slide on {} deg",
                deg(grade)
            );
        } else {
            // The stiction law is regularised (viscous below v_s = 0.05 m/s): "holding" is a
            // creep well below v_s.
            assert!(
                speed < 0.025 && down < 0.1,
                "it should hold on {} deg",
                deg(grade)
            );
        }
    }
}
