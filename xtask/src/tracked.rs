//! `cargo xtask tracked` — the tracked vehicle's 14-DOF drivetrain study: modal analysis and
//! the time response to a drive-torque step on a grade, written to `target/tracked/`:
//! `drivetrain_modes.csv` (`mode,frequency_hz,damping_ratio,exact_frequency_hz,
//! exact_damping_ratio`), `drivetrain_step.csv` and its plot `drivetrain_step.svg`.
//!
//! The physics is `trrex_models::tracked::{drivetrain, modal, response}`; this task only
//! writes files (the plot through the `trrex` plotting used for every result file).

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context;
use trrex::results::{Column, Recording, ResultSink};
use trrex_models::tracked::drivetrain::{theta, x};
use trrex_models::tracked::{modal, report, response, VehicleFile};

use crate::workspace;

/// Options of `cargo xtask tracked`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Vehicle file [default: models/params/tracked/support_equipment.toml].
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Grade, degrees [default: the climb scenario's slope].
    #[arg(long, allow_negative_numbers = true)]
    pub slope_deg: Option<f64>,
    /// Drive-torque step, N m [default: the climb scenario's theoretical torque].
    #[arg(long, allow_negative_numbers = true)]
    pub torque: Option<f64>,
    /// Simulated time, s.
    #[arg(long, default_value_t = 1.5)]
    pub duration: f64,
}

/// Runs `cargo xtask tracked`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let file = match &args.vehicle {
        Some(p) => VehicleFile::from_path(p).map_err(|e| anyhow::anyhow!("{e}"))?,
        None => VehicleFile::support_equipment(),
    };
    let p = file
        .drivetrain
        .clone()
        .context("the vehicle file has no [drivetrain] table")?;
    let climb = report::scenario(&file.vehicle, &file.scenario.climb);
    let slope = args
        .slope_deg
        .map_or(climb.resistances.slope, f64::to_radians);
    let torque = args.torque.unwrap_or_else(|| {
        trrex_models::tracked::driving::sprocket_torque(
            climb.resistances.total(),
            file.vehicle.sprocket_radius,
        )
    });
    let g = file.vehicle.g;
    let out = workspace::target().join("tracked");
    std::fs::create_dir_all(&out)?;

    let sys = trrex_models::tracked::drivetrain::assemble(&p, g, slope, torque);
    let modes = modal::undamped_modes(&sys).context("M is not positive definite")?;
    let damped = modal::damped_modes(&sys).context("M is singular")?;
    let mut csv =
        String::from("mode,frequency_hz,damping_ratio,exact_frequency_hz,exact_damping_ratio\n");
    for (i, (m, d)) in modes.iter().zip(&damped).enumerate() {
        let tau = std::f64::consts::TAU;
        writeln!(
            csv,
            "{},{:.4},{:.5},{:.4},{:.5}",
            i + 1,
            m.frequency_hz,
            m.damping_ratio,
            d.omega / tau,
            d.damping_ratio
        )?;
    }
    std::fs::write(out.join("drivetrain_modes.csv"), &csv)?;

    let resp = response::torque_step(&p, g, slope, torque, args.duration, 1e-3)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let [r1, _, _] = p.radii;
    let col = |name: &str, unit: &str| Column {
        name: name.into(),
        unit: Some(unit.into()),
        boolean: false,
        discrete: false,
        display: None,
    };
    let columns = [
        col("x1", "m"),
        col("x5", "m"),
        col("x9", "m"),
        col("x10", "m"),
        col("R1_theta1", "m"),
        col("mesh_force", "N"),
        col("dissipated", "J"),
    ];
    let mut rec = Recording::default();
    let mut writer = trrex::results::CsvWriter::create(&out.join("drivetrain_step.csv"))
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    rec.begin(&columns).map_err(|e| anyhow::anyhow!("{e}"))?;
    writer.begin(&columns).map_err(|e| anyhow::anyhow!("{e}"))?;
    for s in &resp.samples {
        let w1 = r1 * s.q[theta(1)];
        let row = [
            s.q[x(1)],
            s.q[x(5)],
            s.q[x(9)],
            s.q[x(10)],
            w1,
            p.ke * (w1 - s.q[x(1)]),
            s.dissipated,
        ];
        rec.row(s.t, &row).map_err(|e| anyhow::anyhow!("{e}"))?;
        writer.row(s.t, &row).map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    writer.flush().map_err(|e| anyhow::anyhow!("{e}"))?;
    let svg = out.join("drivetrain_step.svg");
    let title = format!(
        "14-DOF drivetrain: {torque:.1} N m drive-torque step on {:.1} deg",
        slope.to_degrees()
    );
    trrex::plot::plot_svg(&rec, &svg, &title).map_err(|e| anyhow::anyhow!("{e}"))?;
    println!(
        "xtask tracked: lowest modes {:.2} Hz (zeta {:.3}), {:.1} Hz, {:.1} Hz; wrote {}",
        modes[0].frequency_hz,
        modes[0].damping_ratio,
        modes[1].frequency_hz,
        modes[2].frequency_hz,
        out.display()
    );
    Ok(())
}
