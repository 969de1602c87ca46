//! Figures the README states, held to the precision it states them with.

/// Asserts that `value` reads as `stated` when written with `decimals` decimals, as the README
/// gives it: a change to the model that moves a published figure fails here until the README
/// (and this test) say the new figure.
pub fn assert_stated(what: &str, value: f64, stated: f64, decimals: i32) {
    let half = 0.5 * 10f64.powi(-decimals);
    assert!(
        (value - stated).abs() <= half,
        "{what}: the README states {stated:.prec$}, the model gives {value:.6} (update the \
         README if the change is intended)",
        prec = decimals.max(0) as usize
    );
}
