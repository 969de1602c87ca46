//! Track geometry of the 3-D model: the lower envelope of each track and its contact nodes.
//!
//! # Body frame
//! Origin at the centre of mass, x forward, y left, z up (the frame of [`crate::multibody`]).
//! Standing level, the ground line (the bottom run of both tracks) is at z = −h; the rear
//! support-wheel contact at x = −L1, the front one at x = L − L1. The centre of mass is e toward
//! the right track: the track centre lines are at y = B/2 + e (left) and y = −(B/2 − e)
//! (right).
//!
//! # Envelope
//! In the x-z plane each track's ground-facing side runs, in the direction of increasing arc
//! length s: around the rear (drive) wheel from 60° above its rearmost point down to its
//! tangent point, along the straight rear run to the rear support contact, along the bottom
//! run to the front support contact, up the front run to the guide wheel and around it to 60°
//! above its foremost point. Both end wheels have the sprocket radius r, their centres at
//! `front_wheel_height` / `rear_wheel_height` above the ground line and
//! `front_wheel_overhang` / `rear_wheel_overhang` beyond the support contacts; the support
//! wheels are taken as points on the ground line. The envelope is cut
//! into [`NODES`] segments, each piece into equal ones in proportion to its length; a node sits
//! at each segment's middle with the unit tangent t (direction of increasing s) there, so no
//! node sits on a corner where the track turns. Each node is a ball of radius ρ (0.6 of the
//! largest spacing) touching the envelope from inside: the balls overlap, so a terrain edge
//! meeting the track between two nodes pushes on the nearer ball along the line from the edge
//! to its centre, as it would push on the track there.
//!
//! Track motion: with sprocket speed ω (rad/s, positive driving forward) the track's elements
//! move along the envelope at ds/dt = −r ω (rearward along the bottom run).

use nalgebra::Vector3;

use crate::tracked::vehicle::{Body, Vehicle};

/// Contact nodes per track.
pub const NODES: usize = 24;

/// Ball radius of the nodes as a fraction of the largest node spacing: more than half, so the
/// balls overlap and a terrain edge between two nodes still touches one of them.
pub const BALL_FRACTION: f64 = 0.6;

/// One contact node, body frame (y = 0: the track's centre line is added per track): a ball of
/// the envelope's radius whose outermost point lies on the envelope.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Node {
    /// Ball centre (x, 0, z), m: the envelope point moved inward by the ball radius.
    pub position: Vector3<f64>,
    /// Unit tangent of the envelope (direction of increasing s), –.
    pub tangent: Vector3<f64>,
    /// Arc position s along the envelope, m.
    pub s: f64,
    /// Length of envelope the node stands for, m.
    pub ds: f64,
}

/// The envelope of one track and its nodes.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Envelope {
    /// The nodes, in increasing s (rear to front).
    pub nodes: Vec<Node>,
    /// Total length, m.
    pub length: f64,
    /// Ball radius ρ of the nodes, m.
    pub radius: f64,
}

/// One piece of the envelope: a straight segment or a circular arc.
#[derive(Clone, Copy, Debug)]
enum Piece {
    Line {
        from: (f64, f64),
        to: (f64, f64),
    },
    /// Centre, radius, start and end angle (rad, measured from +x toward +z).
    Arc {
        centre: (f64, f64),
        radius: f64,
        start: f64,
        end: f64,
    },
}

impl Piece {
    fn length(&self) -> f64 {
        match *self {
            Piece::Line { from, to } => (to.0 - from.0).hypot(to.1 - from.1),
            Piece::Arc {
                radius, start, end, ..
            } => radius * (end - start).abs(),
        }
    }

    /// Point and unit tangent at the fraction `u` ∈ [0, 1] of the piece.
    fn at(&self, u: f64) -> ((f64, f64), (f64, f64)) {
        match *self {
            Piece::Line { from, to } => {
                let (dx, dz) = (to.0 - from.0, to.1 - from.1);
                let l = dx.hypot(dz);
                ((from.0 + u * dx, from.1 + u * dz), (dx / l, dz / l))
            }
            Piece::Arc {
                centre,
                radius,
                start,
                end,
            } => {
                let a = start + u * (end - start);
                let sign = (end - start).signum();
                let (s, c) = a.sin_cos();
                (
                    (centre.0 + radius * c, centre.1 + radius * s),
                    (-s * sign, c * sign),
                )
            }
        }
    }
}

/// The lower tangent from the ground-line point `p` to the circle (centre `c`, radius `r`)
/// ahead of it (`forward` = +1) or behind it (−1): the tangent point and the radius angle there.
fn tangent_point(p: (f64, f64), c: (f64, f64), r: f64, forward: f64) -> ((f64, f64), f64) {
    let (dx, dz) = (c.0 - p.0, c.1 - p.1);
    let d = dx.hypot(dz);
    let run = (d * d - r * r).sqrt();
    // Direction of the line from p to the centre, mirrored for the rear so the same formula
    // gives the tangent below the centre.
    let to_centre = dz.atan2(forward * dx);
    let dir = to_centre - (r / d).asin();
    let t = (p.0 + forward * run * dir.cos(), p.1 + run * dir.sin());
    let radius_angle = (t.1 - c.1).atan2(t.0 - c.0);
    (t, radius_angle)
}

impl Envelope {
    /// The envelope of `v`'s tracks with the layout `b`.
    pub fn new(v: &Vehicle, b: &Body) -> Self {
        let h = v.cg_height;
        let (xr, xf) = (-v.cg_to_rear, v.support_length - v.cg_to_rear);
        let r = v.sprocket_radius;
        let rear_c = (xr - b.rear_wheel_overhang, -h + b.rear_wheel_height);
        let front_c = (xf + b.front_wheel_overhang, -h + b.front_wheel_height);
        let top = 60f64.to_radians();
        let pi = std::f64::consts::PI;
        let (rear_t, rear_a) = tangent_point((xr, -h), rear_c, r, -1.0);
        let (front_t, front_a) = tangent_point((xf, -h), front_c, r, 1.0);
        // Rear arc: from 60° above the rearmost point (angle π − 60°) counter-clockwise
        // (increasing angle) down to the tangent point (angle in (π, 3π/2)).
        let rear_a = if rear_a < 0.0 {
            rear_a + 2.0 * pi
        } else {
            rear_a
        };
        let pieces = [
            Piece::Arc {
                centre: rear_c,
                radius: r,
                start: pi - top,
                end: rear_a,
            },
            Piece::Line {
                from: rear_t,
                to: (xr, -h),
            },
            Piece::Line {
                from: (xr, -h),
                to: (xf, -h),
            },
            Piece::Line {
                from: (xf, -h),
                to: front_t,
            },
            Piece::Arc {
                centre: front_c,
                radius: r,
                start: front_a,
                end: top,
            },
        ];
        let lengths: Vec<f64> = pieces.iter().map(Piece::length).collect();
        let length: f64 = lengths.iter().sum();
        // Nodes per piece in proportion to its length (at least one), the bottom run taking
        // the remainder; each piece's nodes at the middles of its equal segments, so no node
        // sits at a corner where the track turns (an element touching the ground there would
        // move along the inclined run).
        let mut count: Vec<usize> = lengths
            .iter()
            .map(|l| ((l / length * NODES as f64).round() as usize).max(1))
            .collect();
        let others: usize = count
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != 2)
            .map(|(_, c)| c)
            .sum();
        count[2] = NODES - others;
        let radius = BALL_FRACTION
            * lengths
                .iter()
                .zip(&count)
                .map(|(l, c)| l / *c as f64)
                .fold(0.0, f64::max);
        let mut nodes = Vec::with_capacity(NODES);
        let mut s0 = 0.0;
        for (i, piece) in pieces.iter().enumerate() {
            let ds = lengths[i] / count[i] as f64;
            for j in 0..count[i] {
                let u = (j as f64 + 0.5) / count[i] as f64;
                let ((x, z), (tx, tz)) = piece.at(u);
                // Inward normal of the lower envelope: the tangent turned by +90° in x-z.
                let (nx, nz) = (-tz, tx);
                nodes.push(Node {
                    position: Vector3::new(x + radius * nx, 0.0, z + radius * nz),
                    tangent: Vector3::new(tx, 0.0, tz),
                    s: s0 + u * lengths[i],
                    ds,
                });
            }
            s0 += lengths[i];
        }
        Self {
            nodes,
            length,
            radius,
        }
    }
}
