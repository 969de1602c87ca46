//! Event location inside one accepted step, shared by [`super::Dopri5`] and [`super::FixedStep`].
//!
//! An integrator hands over the step `[t_left, t_right]`, the event values at its left end and a
//! [`Path`] that evaluates the solution anywhere inside the step (the DOPRI5 dense output, or an
//! RK4 re-step from the left end). The scan:
//!
//! 1. splits the step into `samples` equal sub-intervals (1 = endpoints only, as ode45) and
//!    evaluates every `g_i` at each sub-interval end;
//! 2. counts a crossing of event `i` on `[a, b]` when `g_i(a)` has the strict "before" sign of the
//!    requested [`Direction`] and `g_i(b)` is zero or of the other sign. A zero at the left end is
//!    therefore never an event: a function must first move away from zero;
//! 3. locates each crossing with the Anderson–Björck variant of regula falsi until the bracket is
//!    no wider than `tol`, and returns the earliest. The reported time is the bracket end on the
//!    "after" side, so the returned state already satisfies the crossed condition and restarting
//!    from it cannot fire the same crossing again.
//!
//! After an event or a reset the integrator starts *fresh*: the left values are then taken a tiny
//! offset after the start point (see [`fresh_offset`]), which is how a zero (or a round-off sliver
//! of the wrong sign) at the initial point is ignored, like ode45 does, while a function that
//! leaves zero and comes back within the first step is still caught.

use super::{scratch, Direction, EventFunctions, SMALL_EVENTS};
use nalgebra::SVector;

/// The solution inside one step, evaluated on demand.
pub(crate) trait Path<const N: usize> {
    /// The state at time `t` inside the step (s).
    fn at(&mut self, t: f64) -> SVector<f64, N>;
}

/// A located event: index, time (s) and the state there.
pub(crate) struct Located<const N: usize> {
    pub index: usize,
    pub t: f64,
    pub y: SVector<f64, N>,
}

/// The offset after a fresh start at `t` (s) over which a zero of an event function is ignored:
/// the event tolerance, but never less than a few ulps of `t` so that `t + offset > t`.
pub(crate) fn fresh_offset(t: f64, event_tol: f64) -> f64 {
    event_tol
        .max(8.0 * f64::EPSILON * t.abs())
        .max(f64::MIN_POSITIVE)
}

/// Whether `(before, after)` values of one event function make a crossing in `dir`.
pub(crate) fn crosses(dir: Direction, before: f64, after: f64) -> bool {
    let rising = before < 0.0 && after >= 0.0;
    let falling = before > 0.0 && after <= 0.0;
    match dir {
        Direction::Rising => rising,
        Direction::Falling => falling,
        Direction::Either => rising || falling,
    }
}

/// Everything the scan of one step needs besides the path.
pub(crate) struct Step<'a, const N: usize> {
    /// Left end of the step (s).
    pub t_left: f64,
    /// Right end of the step (s).
    pub t_right: f64,
    /// The state at the right end (used as is, not re-evaluated).
    pub y_right: &'a SVector<f64, N>,
    /// `g` at the left end; ignored when `fresh`.
    pub g_left: &'a [f64],
    /// The step starts at a fresh start point (after an event, a reset or at creation).
    pub fresh: bool,
    /// Bracket width at which root finding stops (s).
    pub tol: f64,
    /// Number of sub-intervals checked for sign changes (≥ 1).
    pub samples: usize,
}

/// Scans one step for events; `g_right` receives `g` at the right end (the next left values).
/// Returns the earliest located crossing, or `None`.
pub(crate) fn scan<const N: usize, E: EventFunctions<N>, P: Path<N>>(
    events: &E,
    path: &mut P,
    step: &Step<'_, N>,
    g_right: &mut [f64],
) -> Option<Located<N>> {
    let m = events.count();
    if m == 0 {
        return None;
    }
    let (mut stack_a, mut stack_b) = ([0.0; SMALL_EVENTS], [0.0; SMALL_EVENTS]);
    let (mut heap_a, mut heap_b) = (Vec::new(), Vec::new());
    let mut g_a = scratch(m, &mut stack_a, &mut heap_a);
    let mut t_a = step.t_left;
    if step.fresh {
        let t_probe = step.t_left + fresh_offset(step.t_left, step.tol);
        if t_probe < step.t_right {
            events.eval(t_probe, &path.at(t_probe), g_a);
            t_a = t_probe;
        }
        // else: a step shorter than the offset; the zero left values mean "no sign yet".
    } else {
        g_a.copy_from_slice(step.g_left);
    }
    let samples = step.samples.max(1);
    let width = step.t_right - step.t_left;
    let mut g_b = scratch(m, &mut stack_b, &mut heap_b);
    for k in 1..=samples {
        let t_b = if k == samples {
            step.t_right
        } else {
            step.t_left + width * (k as f64 / samples as f64)
        };
        if t_b <= t_a {
            continue;
        }
        let y_b = if k == samples {
            *step.y_right
        } else {
            path.at(t_b)
        };
        events.eval(t_b, &y_b, g_b);
        if let Some(found) = earliest_in(events, path, (t_a, g_a), (t_b, g_b, &y_b), step.tol) {
            return Some(found);
        }
        std::mem::swap(&mut g_a, &mut g_b);
        t_a = t_b;
    }
    // After the loop `g_a` holds the values at `t_right` (the last sub-interval always runs).
    g_right.copy_from_slice(g_a);
    None
}

/// The earliest crossing on `[t_a, t_b]` among all event functions.
fn earliest_in<const N: usize, E: EventFunctions<N>, P: Path<N>>(
    events: &E,
    path: &mut P,
    (t_a, g_a): (f64, &[f64]),
    (t_b, g_b, y_b): (f64, &[f64], &SVector<f64, N>),
    tol: f64,
) -> Option<Located<N>> {
    let mut best: Option<(usize, f64)> = None;
    for i in 0..g_a.len() {
        if !crosses(events.direction(i), g_a[i], g_b[i]) {
            continue;
        }
        // Only the part of the interval before the best root so far can hold an earlier one.
        let t_hi = best.map_or(t_b, |(_, t)| t);
        let root = if t_hi < t_b {
            let g_hi = value(events, path, i, t_hi);
            if !crosses(events.direction(i), g_a[i], g_hi) {
                continue;
            }
            anderson_bjorck(events, path, i, (t_a, g_a[i]), (t_hi, g_hi), tol)
        } else {
            anderson_bjorck(events, path, i, (t_a, g_a[i]), (t_b, g_b[i]), tol)
        };
        if best.is_none_or(|(_, t)| root < t) {
            best = Some((i, root));
        }
    }
    best.map(|(index, t)| Located {
        index,
        t,
        y: if t == t_b { *y_b } else { path.at(t) },
    })
}

/// Event function `i` at time `t` on the path.
fn value<const N: usize, E: EventFunctions<N>, P: Path<N>>(
    events: &E,
    path: &mut P,
    i: usize,
    t: f64,
) -> f64 {
    events.eval_one(t, &path.at(t), i)
}

/// Anderson–Björck regula falsi on `[a, b]` where `g(a)` has the strict "before" sign and `g(b)`
/// is zero or of the other sign. Returns the "after" bracket end once the bracket is `tol` wide
/// (or no representable point lies strictly inside).
///
/// When the same end is kept twice in a row its value is scaled by `m = 1 - f_new/f_replaced`
/// (½ when that is not positive — the Illinois factor), which restores superlinear convergence
/// where plain regula falsi would creep from one side. A trial point closer than `tol/2` to an
/// end is pushed to `tol/2` inside, so once the root is pinned from one side the next point lands
/// on the other and the bracket closes.
fn anderson_bjorck<const N: usize, E: EventFunctions<N>, P: Path<N>>(
    events: &E,
    path: &mut P,
    i: usize,
    (mut a, mut fa): (f64, f64),
    (mut b, mut fb): (f64, f64),
    tol: f64,
) -> f64 {
    let before = fa.signum();
    // +1: `b` was replaced last, -1: `a` was replaced last.
    let mut last = 0i8;
    let scale = |f_new: f64, f_replaced: f64| {
        let m = 1.0 - f_new / f_replaced;
        if m > 0.0 {
            m
        } else {
            0.5
        }
    };
    for _ in 0..200 {
        if fb == 0.0 || b - a <= tol {
            break;
        }
        let push = 0.5 * tol;
        let mut c = (fa * b - fb * a) / (fa - fb);
        if !(c > a && c < b) {
            c = 0.5 * (a + b);
        }
        c = c.clamp(a + push, b - push);
        if !(c > a && c < b) {
            break;
        }
        let fc = value(events, path, i, c);
        if fc * before > 0.0 {
            if last == -1 {
                fb *= scale(fc, fa);
            }
            a = c;
            fa = fc;
            last = -1;
        } else {
            if last == 1 {
                fa *= scale(fc, fb);
            }
            b = c;
            fb = fc;
            last = 1;
        }
    }
    b
}
