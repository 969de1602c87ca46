//! Limit angles and passability (paper §2.3-2.4).
//!
//! Quasi-static moment balances of the rigid vehicle on a plane of slope α, with the centre of
//! mass at height h (m) above the ground and at horizontal distances a (m) from the contact
//! edge it would tip about:
//!
//! - uphill (rearward) tip-over about the rear contact A: G h sin α = G L1 cos α at the limit,
//!   α₁ = atan(L1 / h) (paper eq. 13);
//! - downhill (forward) tip-over about the front contact E: α₂ = atan((L − L1) / h) (eq. 16);
//! - cross-slope tip-over about the downhill track C, the centre of mass e (m) toward it:
//!   δ = atan((B/2 − e) / h) (eq. 19);
//! - slip: the slope whose weight component equals the adhesion φ G cos α, ϕ = atan φ (eq. 20).
//!
//! L1 is the distance from the centre of mass to the rear contact. The paper's text calls it
//! the distance "from the front support wheel", but its equations (and the numbers 69.68° and
//! 65.31° it prints) use it as the arm of the rearward tip about the rear contact A.

/// Uphill (rearward) tip-over limit α₁ = atan(L1/h), rad; `cg_to_rear` L1 and `cg_height` h
/// in m.
pub fn uphill_tipover(cg_to_rear: f64, cg_height: f64) -> f64 {
    cg_to_rear.atan2(cg_height)
}

/// Downhill (forward) tip-over limit α₂ = atan((L − L1)/h), rad; lengths in m.
pub fn downhill_tipover(support_length: f64, cg_to_rear: f64, cg_height: f64) -> f64 {
    (support_length - cg_to_rear).atan2(cg_height)
}

/// Cross-slope tip-over limit δ = atan((B/2 − e)/h), rad, the centre of mass `e` m toward the
/// downhill track; lengths in m.
pub fn cross_slope_tipover(gauge: f64, e: f64, cg_height: f64) -> f64 {
    (0.5 * gauge - e).atan2(cg_height)
}

/// The eccentricity e (m) for which the cross-slope limit is `delta` (rad): the inverse of
/// [`cross_slope_tipover`], e = B/2 − h tan δ.
pub fn eccentricity_from_cross_slope(gauge: f64, cg_height: f64, delta: f64) -> f64 {
    0.5 * gauge - cg_height * delta.tan()
}

/// Slip limit ϕ = atan φ, rad.
pub fn slip_limit(adhesion: f64) -> f64 {
    adhesion.atan()
}

/// Step height H(γ) = (a − h tan γ) sin γ (m) at which the centre of mass stands vertically
/// above the step edge while the vehicle, pitched by γ (rad), rests on its rear contact and
/// the edge; `arm` a (m) is the distance along the track from the rear contact to the foot of
/// the centre of mass (the paper's eq. 21 with its L − L1), `cg_height` h (m). The vehicle
/// passes a step of height H if the centre of mass reaches the edge: H ≤ H(γ) for some
/// attainable γ.
pub fn step_height_at_tilt(arm: f64, cg_height: f64, tilt: f64) -> f64 {
    (arm - cg_height * tilt.tan()) * tilt.sin()
}

/// The largest step (m) the criterion of [`step_height_at_tilt`] allows, and the tilt (rad)
/// where it is reached, for tilts up to `max_tilt` (rad; the track can pull the vehicle up the
/// edge only while the slope it climbs stays within the slip limit). Golden-section search
/// (H(γ) is unimodal on (0, π/2)).
pub fn max_step_height(arm: f64, cg_height: f64, max_tilt: f64) -> (f64, f64) {
    let h = |g: f64| step_height_at_tilt(arm, cg_height, g);
    let (mut lo, mut hi) = (0.0, max_tilt.min(std::f64::consts::FRAC_PI_2 - 1e-9));
    let r = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..200 {
        let (m1, m2) = (hi - r * (hi - lo), lo + r * (hi - lo));
        if h(m1) < h(m2) {
            lo = m1;
        } else {
            hi = m2;
        }
        if hi - lo < 1e-12 {
            break;
        }
    }
    let g = 0.5 * (lo + hi);
    (h(g), g)
}

/// The widest gully (m) the vehicle bridges without its centre of mass losing support: the
/// front contact must reach the far edge before the centre of mass leaves the near one, and
/// the rear contact must leave the near edge only once the centre of mass is over the far one,
/// so D < min(L1, L − L1) (paper §2.4.2, which prints the condition as "L1, L2 > B"; B there
/// must be the gully width D, since B = 800 mm exceeds both lengths).
pub fn max_gully_width(support_length: f64, cg_to_rear: f64) -> f64 {
    cg_to_rear.min(support_length - cg_to_rear)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_criterion_peaks_inside_the_range() {
        let (h, g) = max_step_height(0.554, 0.205, 1.5);
        assert!(g > 0.5 && g < 1.0, "{g}");
        for t in [0.3, 0.6, 0.9, 1.2] {
            assert!(step_height_at_tilt(0.554, 0.205, t) <= h + 1e-12);
        }
        let e = eccentricity_from_cross_slope(0.8, 0.205, cross_slope_tipover(0.8, 0.1, 0.205));
        assert!((e - 0.1).abs() < 1e-12);
    }
}
