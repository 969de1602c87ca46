//! The tethered mode (`tether::halves`): the two halves on the crater, the anchor, the winch
//! lowering half 2 to the floor and hauling it back to re-dock, with the invariants of the
//! module docs — tension never negative, separation within the paid-out length plus its
//! stretch, the energy balance through the drum, momentum in free fall — and the anchor's limit.

use nalgebra::Vector3;
use trrex_models::tether::halves::{Halves, HalvesConfig, HalvesOutputs};

fn config() -> HalvesConfig {
    HalvesConfig::builtin()
}

/// The line's stretch never exceeds this strain (-): 700 N of elastic tension in the 7e5 N
/// line, 3.5 times the clutch's limit (a UHMWPE line breaks near 3 %).
const STRAIN_MAX: f64 = 1e-3;

/// Checks the invariants at one sample and returns the outputs: tension never negative; the
/// halves never farther apart than the paid-out length plus the stretch (at most
/// [`STRAIN_MAX`]); the energy balance closes to 1e-6 of `scale` (J); nothing non-finite.
fn check(h: &Halves, scale: f64) -> HalvesOutputs {
    let o = h.outputs();
    let t = h.time();
    assert!(o.tension >= 0.0, "t = {t}: tension {} N", o.tension);
    assert!(
        o.separation <= o.free_length * (1.0 + STRAIN_MAX),
        "t = {t}: separation {} m > paid out {} m plus stretch",
        o.separation,
        o.free_length
    );
    assert!(
        o.energy_residual.abs() <= 1e-6 * scale,
        "t = {t}: energy balance off by {} J (E {} J, works {:?})",
        o.energy_residual,
        o.energy,
        o.works
    );
    for v in o.p1.iter().chain(&o.p2).chain(&o.v1).chain(&o.v2) {
        assert!(v.is_finite(), "t = {t}: {o:?}");
    }
    o
}

#[derive(Debug, PartialEq)]
enum Phase {
    Lowering,
    OnFloor,
    Hauling,
    Docked,
}

/// Reel acceleration of the operator's commands (m/s²): a stiff line snatches when a winch
/// steps its speed (the half cannot follow at once, the line goes slack and catches it).
const RAMP: f64 = 0.1;

/// The descent the FMU's mission does, decided from the outputs: anchor, pay out (ramped to
/// 0.2 m/s) until half 2 rests on the floor with the line slack, take up the slack slowly, haul
/// in at 0.2 m/s, slow down for the last metre, until docked. Returns the phase log, the
/// halves, the lowest z of half 2 and the largest strain.
fn descent(c: HalvesConfig, step: f64) -> (Vec<(f64, Phase)>, Halves, f64, f64) {
    let scale = c.halves.mass2 * c.halves.g * c.crater.depth;
    let floor_z = -c.crater.depth + c.halves.radius;
    let mut h = Halves::split(c, 0.0, [c.crater.rim_x, 0.0, c.halves.radius], [0.0; 3]).unwrap();
    h.set_anchor(true);
    h.set_winch_speed(c.split.push_speed);
    let mut log = vec![(0.0, Phase::Lowering)];
    let (mut lowest, mut strain): (f64, f64) = (0.0, 0.0);
    // The winch already pays out at the split's push speed when the halves part.
    let push = c.split.push_speed;
    let (mut t, mut cmd, mut target): (f64, f64, f64) = (0.0, push, 0.2);
    let mut rest = 0.0;
    while t < 400.0 {
        cmd += (target - cmd).clamp(-RAMP * step, RAMP * step);
        h.set_winch_speed(cmd);
        t += step;
        h.advance_to(t).unwrap();
        let o = check(&h, scale);
        lowest = lowest.min(o.p2[2]);
        strain = strain.max(o.strain);
        match log.last().unwrap().1 {
            Phase::Lowering => {
                let speed = Vector3::from(o.v2).norm();
                let on_floor = o.p2[2] < floor_z + 0.01 && speed < 1e-3 && o.tension == 0.0;
                rest = if on_floor { rest + step } else { 0.0 };
                if rest >= 0.5 {
                    (cmd, target) = (0.0, -0.05);
                    log.push((t, Phase::OnFloor));
                }
            }
            Phase::OnFloor => {
                if o.tension > 5.0 {
                    target = -0.2;
                    log.push((t, Phase::Hauling));
                }
            }
            Phase::Hauling => {
                if o.free_length < 1.0 {
                    target = -0.05;
                }
                if o.docked {
                    log.push((t, Phase::Docked));
                    h.set_winch_speed(0.0);
                    break;
                }
            }
            Phase::Docked => unreachable!(),
        }
    }
    (log, h, lowest, strain)
}

#[test]
fn half_two_is_lowered_to_the_floor_hauled_back_and_docks_with_the_invariants_holding() {
    let c = config();
    let (log, h, lowest, strain) = descent(c, 0.05);
    let phases: Vec<&Phase> = log.iter().map(|(_, p)| p).collect();
    assert_eq!(
        phases,
        [
            &Phase::Lowering,
            &Phase::OnFloor,
            &Phase::Hauling,
            &Phase::Docked
        ],
        "{log:?}"
    );
    let floor_z = -c.crater.depth + c.halves.radius;
    assert!(
        (lowest - floor_z).abs() < 0.01,
        "half 2 reached z = {lowest} m"
    );
    let o = h.outputs();
    assert!(o.docked && o.anchored);
    // Back on the rim, next to half 1, and half 1 held by its anchor.
    assert!((o.p2[2] - c.halves.radius).abs() < 0.02, "{o:?}");
    assert!(o.anchor_drag < 0.005, "anchor dragged {} m", o.anchor_drag);
    assert!((o.p1[0] - (c.crater.rim_x - 0.15)).abs() < 0.01, "{o:?}");
    // The latch merges slow halves: little is lost.
    assert!(o.docking_loss < 0.5, "docking loss {} J", o.docking_loss);
    println!(
        "{log:?}; strain {strain}; works {:?}; rhs {}",
        o.works,
        h.rhs_evaluations()
    );
}

/// Pays out ramped to 0.2 m/s until `t_end` (s), 0.05 s steps.
fn ramped_lowering(h: &mut Halves, t_end: f64) {
    let mut t = h.time();
    while t < t_end - 1e-9 {
        h.set_winch_speed((h.config().split.push_speed + RAMP * t).min(0.2));
        t += 0.05;
        h.advance_to(t).unwrap();
    }
}

#[test]
fn without_enough_anchor_the_line_drags_half_one_toward_the_crater() {
    let mut c = config();
    c.anchor.mu = 0.3;
    let mut h = Halves::split(c, 0.0, [c.crater.rim_x, 0.0, c.halves.radius], [0.0; 3]).unwrap();
    h.set_anchor(true);
    ramped_lowering(&mut h, 10.0);
    let weak = check(&h, 500.0);
    let (_, strong, _) = {
        let c = config();
        let mut s =
            Halves::split(c, 0.0, [c.crater.rim_x, 0.0, c.halves.radius], [0.0; 3]).unwrap();
        s.set_anchor(true);
        ramped_lowering(&mut s, 10.0);
        ((), s, ())
    };
    let held = strong.outputs();
    assert!(
        held.tension > 50.0,
        "half 2 hangs on the line: {} N",
        held.tension
    );
    assert!(held.anchor_drag < 0.005, "{}", held.anchor_drag);
    assert!(
        weak.anchor_drag > 0.1,
        "weak anchor dragged only {} m",
        weak.anchor_drag
    );
    assert!(weak.p1[0] > held.p1[0] + 0.1);
}

#[test]
fn free_halves_in_the_air_keep_momentum_up_to_gravity_and_the_energy_balance() {
    // High above the crater: no ground force, no anchor; the line goes taut and slack, the
    // winch pays out and hauls in (through the clutch) while they fall.
    let c = config();
    let (m1, m2) = (c.halves.mass1, c.halves.mass2);
    let mut h = Halves::from_state(
        c,
        0.0,
        [-5.0, 0.0, 500.0],
        [-0.3, 0.1, 0.0],
        [-4.2, 0.2, 500.5],
        [0.8, -0.2, 0.4],
        1.0,
    )
    .unwrap();
    let momentum = |o: &HalvesOutputs| Vector3::from(o.v1) * m1 + Vector3::from(o.v2) * m2;
    let q0 = momentum(&h.outputs());
    let mut taut = 0;
    for i in 1..=400 {
        let t = 0.01 * i as f64;
        h.set_winch_speed(if i < 200 { 0.2 } else { -0.2 });
        h.advance_to(t).unwrap();
        let o = check(&h, 1000.0);
        assert_eq!(o.normal, [0.0, 0.0], "in the air");
        taut += usize::from(o.tension > 0.0);
        let expect = q0 + Vector3::new(0.0, 0.0, -(m1 + m2) * c.halves.g * t);
        assert!(
            (momentum(&o) - expect).norm() < 1e-7,
            "t = {t}: momentum {} vs {}",
            momentum(&o),
            expect
        );
    }
    assert!(taut > 20, "the line was taut at {taut} samples only");
}

#[test]
fn a_snapshot_taken_mid_winching_continues_bit_for_bit() {
    let c = config();
    let mut h = Halves::split(c, 0.0, [c.crater.rim_x, 0.0, c.halves.radius], [0.0; 3]).unwrap();
    h.set_anchor(true);
    ramped_lowering(&mut h, 7.0);
    h.advance_to(7.013).unwrap();
    let mut copy = h.clone();
    let bytes = postcard::to_stdvec(&h).unwrap();
    let mut restored: Halves = postcard::from_bytes(&bytes).unwrap();
    let run = |h: &mut Halves| {
        let mut t = 7.013;
        (0..200)
            .map(|_| {
                t += 0.01;
                h.advance_to(t).unwrap();
                let o = h.outputs();
                [o.p2[0], o.p2[2], o.tension, o.free_length].map(f64::to_bits)
            })
            .collect::<Vec<_>>()
    };
    let a = run(&mut h);
    for (what, b) in [("clone", run(&mut copy)), ("postcard", run(&mut restored))] {
        let first = a.iter().zip(&b).position(|(x, y)| x != y);
        assert_eq!(first, None, "the {what} snapshot departs at step {first:?}");
    }
}

#[test]
fn the_split_keeps_the_momentum_and_the_centre_and_adds_only_the_push_off_energy() {
    // A sphere drifting at (0.03, −0.02, 0) m/s splits on the level plateau: the halves'
    // momentum is the sphere's, their centre of mass stays above the sphere's centre (x, y),
    // they are L_min apart, and the kinetic energy grows by the legs' push
    // ½·m₁m₂/(m₁+m₂)·push² exactly.
    let mut c = config();
    c.halves.mass2 = 20.0; // unequal halves: the recoil split matters
    let (m1, m2) = (c.halves.mass1, c.halves.mass2);
    let v = Vector3::new(0.03, -0.02, 0.0);
    let centre = [c.crater.rim_x - 1.0, 0.4, c.halves.radius];
    let h = Halves::split(c, 3.0, centre, v.into()).unwrap();
    assert_eq!(h.time(), 3.0);
    let o = h.outputs();
    let (v1, v2) = (Vector3::from(o.v1), Vector3::from(o.v2));
    let momentum = v1 * m1 + v2 * m2;
    assert!(
        (momentum - v * (m1 + m2)).norm() < 1e-14,
        "momentum {momentum}"
    );
    let com_x = (m1 * o.p1[0] + m2 * o.p2[0]) / (m1 + m2);
    assert!((com_x - centre[0]).abs() < 1e-12, "x {com_x}");
    assert!((o.separation - c.tether.length_min).abs() < 1e-9);
    assert_eq!((o.p1[1], o.p2[1]), (0.4, 0.4));
    let kinetic = 0.5 * m1 * v1.norm_squared() + 0.5 * m2 * v2.norm_squared();
    let push = c.split.push_speed;
    let expect = 0.5 * (m1 + m2) * v.norm_squared() + 0.5 * m1 * m2 / (m1 + m2) * push * push;
    assert!(
        (kinetic - expect).abs() < 1e-12 * expect,
        "{kinetic} vs {expect} J"
    );
    assert!(((v2 - v1).x - push).abs() < 1e-15);
}
