//! 3-D terrains: heights, normals, distances and fillets are consistent with each other and
//! with their geometry; bad descriptions are refused with the field named.

use nalgebra::{Point3, Vector3};
use trrex_models::terrain::blocks::{Block, Blocks};
use trrex_models::terrain::heightfield::HeightField;
use trrex_models::terrain::profile::Profile;
use trrex_models::terrain::{Material, PlaneTerrain, Terrain};

fn regolith() -> Material {
    Material::lunar_regolith()
}

fn rock() -> Material {
    Material {
        name: "rock".into(),
        mu_s: 0.6,
        mu_d: 0.5,
        ..regolith()
    }
}

/// The gradient equals central differences of the height, and the normal is the unit vector
/// (−h_x, −h_y, 1)/|…| with n_z > 0, at `points` (chosen away from kinks).
fn check_gradient(t: &dyn Terrain, points: &[(f64, f64)]) {
    let e = 1e-6;
    for &(x, y) in points {
        let fd_x = (t.height(x + e, y) - t.height(x - e, y)) / (2.0 * e);
        let fd_y = (t.height(x, y + e) - t.height(x, y - e)) / (2.0 * e);
        let (hx, hy) = t.gradient(x, y);
        assert!(
            (hx - fd_x).abs() < 1e-6 && (hy - fd_y).abs() < 1e-6,
            "gradient at ({x}, {y}): ({hx}, {hy}) vs ({fd_x}, {fd_y})"
        );
        let n = t.normal(x, y);
        assert!((n.norm() - 1.0).abs() < 1e-12 && n.z > 0.0);
        // The normal is orthogonal to both surface tangents.
        let tx = Vector3::new(1.0, 0.0, hx);
        let ty = Vector3::new(0.0, 1.0, hy);
        assert!(n.dot(&tx).abs() < 1e-12 && n.dot(&ty).abs() < 1e-12);
    }
}

#[test]
fn a_slope_rises_the_stated_way_and_its_distance_is_exact() {
    let grade = 30f64.to_radians();
    let bank = -10f64.to_radians();
    let t = PlaneTerrain::slope(0.5, grade, bank, regolith());
    assert!((t.height(1.0, 0.0) - (0.5 + grade.tan())).abs() < 1e-15);
    assert!(t.height(0.0, 1.0) < 0.5, "negative bank falls toward +y");
    check_gradient(&t, &[(0.0, 0.0), (3.0, -2.0)]);
    // A point offset along the normal by d from a surface point is at distance d.
    let base = Point3::new(2.0, 1.0, t.height(2.0, 1.0));
    for d in [-0.01, 0.0, 0.25] {
        let (dist, n) = t.distance(&(base + t.normal(2.0, 1.0) * d));
        assert!((dist - d).abs() < 1e-14, "distance {dist} for offset {d}");
        assert!((n - t.normal(0.0, 0.0)).norm() < 1e-15);
    }
    // Normal of a 30° grade points back down the slope: n_x = −sin 30° when bank = 0.
    let climb = PlaneTerrain::slope(0.0, grade, 0.0, regolith());
    assert!((climb.normal(0.0, 0.0).x + 0.5).abs() < 1e-15);
    assert_eq!(climb.material(0.0, 0.0).name, "regolith");
}

#[test]
fn impact_stiffness_in_si_gives_the_thesis_force() {
    let m = regolith();
    m.validate().unwrap();
    let law = m.normal_law();
    // 1 mm of penetration at rest: k·1ᵉ = 500 N; 0.5 mm: 500·0.5^1.2 N.
    assert!((law.force(1e-3, 0.0) - 500.0).abs() < 1e-9);
    assert!((law.force(5e-4, 0.0) - 500.0 * 0.5f64.powf(1.2)).abs() < 1e-9);
    // Damping: c_max = 5 N s/mm once the depth exceeds 0.1 mm, zero at first touch.
    assert!((law.force(2e-4, 0.01) - law.force(2e-4, 0.0) - 50.0).abs() < 1e-9);
    assert!(law.force(1e-9, 0.01) - law.force(1e-9, 0.0) < 1e-3);
    let mut bad = regolith();
    bad.mu_d = 1.2;
    assert!(bad.validate().unwrap_err().to_string().contains("mu_d"));
}

/// The DRM1-like profile of the tests: flat, 30° climb to 1.5 m, 1 m plateau, 35° descent.
fn climb_profile(fillet: f64) -> Profile {
    let h = 1.5;
    let x1 = 5.0;
    let x2 = x1 + h / 30f64.to_radians().tan();
    let x3 = x2 + 1.0;
    let x4 = x3 + h / 35f64.to_radians().tan();
    Profile::new(
        &[
            (0.0, 0.0),
            (x1, 0.0),
            (x2, h),
            (x3, h),
            (x4, 0.0),
            (x4 + 5.0, 0.0),
        ],
        fillet,
        regolith(),
    )
    .unwrap()
}

#[test]
fn a_filleted_profile_is_smooth_and_keeps_its_slopes() {
    let p = climb_profile(0.3);
    let v = p.vertices().to_vec();
    // Mid-segment slopes are the straight ones.
    let mid = |i: usize| 0.5 * (v[i].0 + v[i + 1].0);
    assert!((p.eval(mid(1)).1 - 30f64.to_radians().tan()).abs() < 1e-12);
    assert!(p.eval(mid(2)).1.abs() < 1e-12 && (p.eval(mid(2)).0 - 1.5).abs() < 1e-12);
    assert!((p.eval(mid(3)).1 + 35f64.to_radians().tan()).abs() < 1e-12);
    // Concave corners are filled (arc above the vertex), convex ones cut (arc below).
    assert!(p.eval(v[1].0).0 > v[1].1 + 1e-3);
    assert!(p.eval(v[2].0).0 < v[2].1 - 1e-3);
    // Height and slope are continuous everywhere (C¹): scan finely across every fillet.
    let (mut x, mut prev) = (0.0, p.eval(0.0));
    while x < v[5].0 {
        x += 1e-4;
        let now = p.eval(x);
        assert!((now.0 - prev.0).abs() < 1e-4 * 1.0001 * (1.0 + prev.1.abs().max(now.1.abs())));
        assert!(
            (now.1 - prev.1).abs() < 2e-3,
            "slope jump at x = {x}: {} -> {}",
            prev.1,
            now.1
        );
        prev = now;
    }
    let pts: Vec<(f64, f64)> = (0..40).map(|k| (0.37 * k as f64 + 0.05, 0.3)).collect();
    check_gradient(&p, &pts);
    // Fillets that cannot fit are refused, naming the vertex.
    let err = Profile::new(
        &[(0.0, 0.0), (1.0, 0.0), (1.1, 0.1), (2.0, 0.1)],
        2.0,
        regolith(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("profile.vertices["), "{err}");
    assert!(Profile::new(&[(0.0, 0.0), (0.0, 1.0)], 0.0, regolith()).is_err());
}

#[test]
fn a_height_field_is_exact_on_bilinear_ground() {
    let f = |x: f64, y: f64| 0.2 + 0.1 * x - 0.05 * y + 0.02 * x * y;
    let hf = HeightField::from_fn((-2.0, -3.0), (0.5, 0.25), (9, 25), regolith(), f).unwrap();
    for &(x, y) in &[(-2.0, -3.0), (0.3, 0.1), (1.99, 2.99), (-1.234, 1.111)] {
        assert!((hf.height(x, y) - f(x, y)).abs() < 1e-13, "({x}, {y})");
    }
    // The gradient of z = a + bx + cy + dxy is (b + dy, c + dx) inside the cells.
    check_gradient(&hf, &[(0.3, 0.1), (-1.234, 1.111), (1.1, -2.3)]);
    let (hx, hy) = hf.gradient(0.3, 0.1);
    assert!((hx - (0.1 + 0.02 * 0.1)).abs() < 1e-12 && (hy - (-0.05 + 0.02 * 0.3)).abs() < 1e-12);
    // Beyond the grid: the border height continues flat.
    assert!((hf.height(10.0, 0.0) - f(2.0, 0.0)).abs() < 1e-13);
    assert_eq!(hf.gradient(10.0, 0.0).0, 0.0);
    let err = HeightField::new(
        (0.0, 0.0),
        (1.0, 1.0),
        (2, 2),
        vec![0.0, 1.0, f64::NAN, 0.0],
        regolith(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("heightfield.z[2]"), "{err}");
    assert!(HeightField::new((0.0, 0.0), (0.0, 1.0), (2, 2), vec![0.0; 4], regolith()).is_err());
}

fn one_block() -> Blocks<PlaneTerrain> {
    let block = Block {
        cx: 3.0,
        cy: 0.6,
        length: 0.5,
        width: 0.8,
        top: 0.2,
        depth: 0.5,
        yaw: 0.0,
        fillet: 0.02,
        material: 0,
    };
    Blocks::new(
        PlaneTerrain::flat(0.0, regolith()),
        vec![block],
        vec![rock()],
    )
    .unwrap()
}

#[test]
fn a_filleted_block_has_a_flat_top_round_edges_and_exact_distances() {
    let t = one_block();
    // Top face, fillet, and the ground beyond.
    assert_eq!(t.height(3.0, 0.6), 0.2);
    let front = 3.0 - 0.25; // front face x
    let r = 0.02;
    // Half way across the fillet (plan distance r/2 from the inner rectangle).
    let d = 0.5 * r;
    let x = front + r - d;
    assert!((t.height(x, 0.6) - (0.2 - r + (r * r - d * d).sqrt())).abs() < 1e-15);
    assert_eq!(t.height(front - 0.01, 0.6), 0.0);
    assert_eq!(t.material(3.0, 0.6).name, "rock");
    assert_eq!(t.material(0.0, 0.0).name, "regolith");
    check_gradient(&t, &[(3.1, 0.7), (x, 0.6), (1.0, 0.0)]);
    // Distances: above the top, in front of the face (horizontal normal), inside (negative).
    let (da, na) = t.distance(&Point3::new(3.0, 0.6, 0.5));
    assert!((da - 0.3).abs() < 1e-14 && (na - Vector3::z()).norm() < 1e-14);
    let (df, nf) = t.distance(&Point3::new(front - 0.05, 0.6, 0.1));
    assert!(
        (df - 0.05).abs() < 1e-14 && (nf + Vector3::x()).norm() < 1e-14,
        "{df} {nf}"
    );
    let (di, _) = t.distance(&Point3::new(front + 0.01, 0.6, 0.1));
    assert!((di + 0.01).abs() < 1e-14);
    // The ground wins far from the block.
    let (dg, ng) = t.distance(&Point3::new(0.0, 0.0, 0.3));
    assert!((dg - 0.3).abs() < 1e-14 && ng.z == 1.0);
    // Edge sensing for contact searches.
    assert!(t.has_edges_near(2.5, 0.6, 0.3));
    assert!(!t.has_edges_near(0.0, 0.0, 0.3));
    // A fillet larger than half a side, and a block that floats, are refused by index and field.
    let mut b = t.blocks()[0].clone();
    b.fillet = 0.3;
    let err = Blocks::new(
        PlaneTerrain::flat(0.0, regolith()),
        vec![t.blocks()[0].clone(), b],
        vec![rock()],
    )
    .unwrap_err();
    assert!(err.to_string().contains("blocks[1].fillet"), "{err}");
    let mut f = t.blocks()[0].clone();
    f.depth = 0.1;
    let err = Blocks::new(PlaneTerrain::flat(0.0, regolith()), vec![f], vec![rock()]).unwrap_err();
    assert!(err.to_string().contains("blocks[0].depth"), "{err}");
}

#[test]
fn a_turned_block_is_the_same_block_turned() {
    let mut b = one_block().blocks()[0].clone();
    b.yaw = 0.5;
    let t = Blocks::new(PlaneTerrain::flat(0.0, regolith()), vec![b], vec![rock()]).unwrap();
    let straight = one_block();
    let (s, c) = 0.5f64.sin_cos();
    for &(u, v, z) in &[
        (0.2, 0.1, 0.3),
        (-0.3, 0.0, 0.1),
        (0.0, 0.45, 0.15),
        (0.24, 0.39, 0.19),
    ] {
        let (x, y) = (3.0 + c * u - s * v, 0.6 + s * u + c * v);
        let (d1, n1) = t.distance(&Point3::new(x, y, z));
        let (d0, n0) = straight.distance(&Point3::new(3.0 + u, 0.6 + v, z));
        assert!((d1 - d0).abs() < 1e-14);
        let turned = Vector3::new(c * n0.x - s * n0.y, s * n0.x + c * n0.y, n0.z);
        assert!((n1 - turned).norm() < 1e-12);
        assert!((t.height(x, y) - straight.height(3.0 + u, 0.6 + v)).abs() < 1e-14);
    }
}
