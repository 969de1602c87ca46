//! `cargo xtask trade` — the lunar rover trade of the thesis (ch. 7-8) on figures of merit from
//! **our own simulations**, run in process on the physics crate (`trrex_models::lunar::merit`);
//! `trrex trade` runs the same missions through `lunar_rover.fmu` (`trrex::trade::simulate`,
//! checked against these drivers by `tests/tests/trade.rs`). The decision analysis is the
//! runtime's (`trrex::trade`), the same code `trrex trade --thesis-data` runs. This variant adds
//! the per-DRM traces and the comparison with the thesis's figures.
//!
//! Every architecture runs in its own thread (the machine has two cores): DRM1 and DRM2
//! critical-speed searches (their first run, at the nominal speed, gives the other figures),
//! the DRM3 minimum-steering-radius search, the slip-stability search on a 6 m circle, and one
//! 6 m circle for the radial error and steering gain. Output in `target/trade/simulated/`: the
//! trade's CSV tables, `report.md` with our numbers beside the thesis's and the reasons for the
//! differences, `runs.csv` (every run and how it ended), per-DRM traces (`traces_DRMn.csv` and
//! SVG plots of acceleration, pitch or roll, and power) and `ranking.svg`.

use anyhow::{anyhow, Context};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;
use trrex::trade::campaign::Settings;
use trrex::trade::compare::{comparison, Nominal, Summary};
use trrex::trade::report::trace_svg;
use trrex::trade::spec::TradeSpec;
use trrex::trade::{analyse, write_all};
use trrex_models::lunar::merit::{self, Mission, Run};
use trrex_models::lunar::{builtin, ARCHITECTURES};

/// Options of `cargo xtask trade`.
#[derive(clap::Args)]
pub struct Args {
    /// The trade description (criteria, polarity, pairwise matrices, weights).
    #[arg(long, default_value = "scripts/lunar/trade.toml")]
    pub spec: PathBuf,
    /// Parent folder of the results (written to <OUT_DIR>/simulated/).
    #[arg(long, default_value = "target/trade")]
    pub out_dir: PathBuf,
    /// Coarse searches (speed steps of 0.3 m/s, four radii): a quick look, not the trade.
    #[arg(long)]
    pub quick: bool,
}

/// Everything simulated for one architecture.
struct Simulated {
    name: String,
    mass: f64,
    drm1_speed: f64,
    drm1: Run,
    drm2_speed: f64,
    drm2: Run,
    min_radius: f64,
    slip_speed: f64,
    circle: Run,
    runs: Vec<Run>,
    seconds: f64,
    /// Searches in which no run completed, and the value scored instead.
    notes: Vec<String>,
}

impl Simulated {
    /// What the report's comparison needs.
    fn summary(&self, s: &Settings) -> Summary {
        let failure = |r: &Run| match &r.outcome {
            merit::Outcome::Completed => None,
            merit::Outcome::Failed(w) => Some(w.clone()),
        };
        Summary {
            name: self.name.clone(),
            mass: self.mass,
            steering_gain: self.circle.path_radius() / s.target_radius,
            nominal: [
                ("DRM1", &self.drm1),
                ("DRM2", &self.drm2),
                ("DRM3 circle", &self.circle),
            ]
            .iter()
            .map(|(w, r)| (w.to_string(), r.speed, failure(r)))
            .collect(),
            notes: self.notes.clone(),
        }
    }

    /// The figure `drm.criterion` (names of `scripts/lunar/trade.toml`).
    fn figure(&self, drm: &str, criterion: &str) -> Option<f64> {
        let nominal = match drm {
            "DRM1" => &self.drm1,
            "DRM2" => &self.drm2,
            _ => &self.circle,
        };
        Some(match (drm, criterion) {
            ("DRM1", "speed") => self.drm1_speed,
            ("DRM2", "speed") => self.drm2_speed,
            ("DRM3", "min_steering_radius") => self.min_radius,
            ("DRM3", "position_error") => self.circle.radial_error_rms(),
            ("DRM3", "slip_stability") => self.slip_speed,
            (_, "a_rms") => nominal.acceleration_rms(),
            (_, "pitch_rms") => nominal.pitch_rms(),
            (_, "roll_rms") => nominal.roll_rms(),
            (_, "mean_power") => nominal.mean_power(),
            (_, "peak_power") => nominal.peak_power(),
            _ => return None,
        })
    }
}

fn simulate(name: &str, s: &Settings) -> Result<Simulated, String> {
    let start = Instant::now();
    let mass = builtin(name)
        .ok_or("no such architecture")?
        .map_err(|e| e.to_string())?
        .tree()
        .map_err(|e| e.to_string())?
        .mass();
    let mut runs = Vec::new();
    let mut notes = Vec::new();
    // A search in which nothing completed is scored with half its slowest speed (or twice its
    // largest radius) so the trade can still normalise; the report lists each such case.
    let mut speed_or_note = |what: &str, found: Option<f64>, tried: &[Run]| {
        found.unwrap_or_else(|| {
            let slowest = tried.iter().map(|r| r.speed).fold(f64::INFINITY, f64::min);
            notes.push(format!(
                "{name} {what}: no run completed down to {slowest} m/s; scored as {} m/s",
                0.5 * slowest
            ));
            0.5 * slowest
        })
    };
    let (v1, r1) = merit::critical_speed(name, Mission::Drm1, s.drm1.0, s.drm1.1, s.drm1.2)?;
    let drm1_speed = speed_or_note("DRM1 critical speed", v1, &r1);
    let drm1 = r1[0].clone();
    runs.extend(r1);
    let (v2, r2) = merit::critical_speed(name, Mission::Drm2, s.drm2.0, s.drm2.1, s.drm2.2)?;
    let drm2_speed = speed_or_note("DRM2 critical speed", v2, &r2);
    let drm2 = r2[0].clone();
    runs.extend(r2);
    let circle_mission = Mission::Drm3 {
        radius: s.target_radius,
    };
    let (v4, r4) = merit::critical_speed(name, circle_mission, s.slip.0, s.slip.1, s.slip.2)?;
    let slip_speed = speed_or_note("DRM3 slip stability", v4, &r4);
    runs.extend(r4);
    let (radius, r3) = merit::min_steering_radius(name, &s.radii, s.drm3_speed)?;
    runs.extend(r3);
    let min_radius = radius.unwrap_or_else(|| {
        let largest = s.radii.iter().copied().fold(0.0, f64::max);
        notes.push(format!(
            "{name} minimum steering radius: no 360° turn completed down from {largest} m; scored as {} m",
            2.0 * largest
        ));
        2.0 * largest
    });
    let circle = merit::run_checked(name, circle_mission, s.drm3_speed, false)?;
    runs.push(circle.clone());
    Ok(Simulated {
        name: name.into(),
        mass,
        drm1_speed,
        drm1,
        drm2_speed,
        drm2,
        min_radius,
        slip_speed,
        circle,
        runs,
        seconds: start.elapsed().as_secs_f64(),
        notes,
    })
}

/// Runs `cargo xtask trade` (from a debug build of xtask, by re-running itself in release:
/// the simulations are the physics crate's, and a debug build of it is some 30 times slower).
pub fn run(args: &Args) -> anyhow::Result<()> {
    if cfg!(debug_assertions) {
        let here = std::env::current_dir()?;
        let mut cmd = crate::workspace::cargo();
        cmd.args(["run", "--quiet", "--release", "-p", "xtask", "--", "trade"]);
        cmd.arg("--spec").arg(here.join(&args.spec));
        cmd.arg("--out-dir").arg(here.join(&args.out_dir));
        if args.quick {
            cmd.arg("--quick");
        }
        return crate::workspace::run(&mut cmd);
    }
    let spec = TradeSpec::load(&args.spec).map_err(|e| anyhow!(e))?;
    let settings = Settings::new(args.quick);
    let t0 = Instant::now();
    eprintln!(
        "xtask trade: simulating {} architectures ({} searches) in parallel",
        ARCHITECTURES.len(),
        if args.quick { "quick" } else { "full" }
    );
    let results: Vec<Result<Simulated, String>> = std::thread::scope(|scope| {
        let handles: Vec<_> = ARCHITECTURES
            .iter()
            .map(|name| {
                let settings = settings.clone();
                scope.spawn(move || {
                    let r = simulate(name, &settings);
                    match &r {
                        Ok(s) => eprintln!(
                            "xtask trade: {name} done in {:.0} s ({} runs)",
                            s.seconds,
                            s.runs.len()
                        ),
                        Err(e) => eprintln!("xtask trade: {name} failed: {e}"),
                    }
                    r
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err("simulation thread panicked".into()))
            })
            .collect()
    });
    let sims: Vec<Simulated> = results
        .into_iter()
        .collect::<Result<_, _>>()
        .map_err(|e| anyhow!(e))?;
    let wall = t0.elapsed().as_secs_f64();
    let data = trrex::trade::simulated_data(
        sims.iter().map(|s| s.name.clone()).collect(),
        sims.iter().map(|s| s.mass).collect(),
        |k, drm, criterion| sims[k].figure(drm, criterion),
    )
    .map_err(|e| anyhow!(e))?;
    let ours = analyse(&spec, &data).map_err(|e| anyhow!("trade on simulated figures: {e}"))?;
    let thesis = analyse(&spec, &TradeSpec::thesis()).map_err(|e| anyhow!(e))?;
    let dir = args.out_dir.join("simulated");
    std::fs::create_dir_all(&dir).with_context(|| dir.display().to_string())?;
    let source = "our own simulations, in process (`cargo xtask trade`: the physics crate \
                  called directly, not lunar_rover.fmu)";
    write_all(&dir, &spec, &ours, source).map_err(|e| anyhow!(e))?;
    let mut report = std::fs::read_to_string(dir.join("report.md"))?;
    let summaries: Vec<Summary> = sims.iter().map(|x| x.summary(&settings)).collect();
    let nominal = Nominal {
        drm1: settings.drm1.0,
        drm2: settings.drm2.0,
        radius: settings.target_radius,
        drm3: settings.drm3_speed,
    };
    let footer = format!(
        "Every run of every search is in `runs.csv`. Simulations: {wall:.0} s wall on this machine, all four architectures in parallel."
    );
    report.push_str(&comparison(
        &spec, &data, &ours, &thesis, &summaries, nominal, &footer,
    ));
    std::fs::write(dir.join("report.md"), report)?;
    std::fs::write(dir.join("runs.csv"), runs_csv(&sims))?;
    traces(&dir, &sims)?;
    eprintln!(
        "xtask trade: wrote {} ({wall:.0} s wall for the simulations)",
        dir.display()
    );
    Ok(())
}

/// `runs.csv`: every run, its speed and outcome.
fn runs_csv(sims: &[Simulated]) -> String {
    let mut s =
        String::from("architecture,mission,radius_m,speed_m_s,outcome,simulated_s,rhs_evals\n");
    for sim in sims {
        for r in &sim.runs {
            let (mission, radius) = mission_name(&r.mission);
            let outcome = match &r.outcome {
                merit::Outcome::Completed => "completed".to_string(),
                merit::Outcome::Failed(why) => format!("failed: {}", why.replace(',', ";")),
            };
            let _ = writeln!(
                s,
                "{},{mission},{radius},{:.2},{outcome},{:.2},{}",
                sim.name,
                r.speed,
                r.samples.last().map_or(0.0, |x| x.t),
                r.rhs_evals
            );
        }
    }
    s
}

fn mission_name(m: &Mission) -> (&'static str, String) {
    match m {
        Mission::Drm1 => ("DRM1", String::new()),
        Mission::Drm2 => ("DRM2", String::new()),
        Mission::Drm3 { radius } => ("DRM3", format!("{radius}")),
    }
}

/// Per-DRM traces of the nominal runs: CSV and SVG plots.
fn traces(dir: &Path, sims: &[Simulated]) -> anyhow::Result<()> {
    for (drm, angle, pick) in [
        (
            "DRM1",
            ("pitch", 1usize),
            (|s: &Simulated| &s.drm1) as fn(&Simulated) -> &Run,
        ),
        ("DRM2", ("roll", 0usize), |s: &Simulated| &s.drm2),
        ("DRM3", ("roll", 0usize), |s: &Simulated| &s.circle),
    ] {
        let mut csv = format!(
            "architecture,t_s,x_m,y_m,z_m,marker_acceleration_m_s2,{}_deg,power_w\n",
            angle.0
        );
        for s in sims {
            for x in &pick(s).samples {
                let _ = writeln!(
                    csv,
                    "{},{:.3},{:.4},{:.4},{:.4},{:.5},{:.4},{:.4}",
                    s.name,
                    x.t,
                    x.position[0],
                    x.position[1],
                    x.position[2],
                    x.marker_acceleration,
                    x.attitude[angle.1].to_degrees(),
                    x.power
                );
            }
        }
        std::fs::write(dir.join(format!("traces_{drm}.csv")), csv)?;
        type Series = Vec<(String, Vec<(f64, f64)>)>;
        let series = |f: &dyn Fn(&merit::Sample) -> f64| -> Series {
            sims.iter()
                .map(|s| {
                    let pts = pick(s).samples.iter().map(|x| (x.t, f(x))).collect();
                    (s.name.clone(), pts)
                })
                .collect()
        };
        let plots: [(&str, String, Series); 3] = [
            (
                "acceleration",
                "marker acceleration [m/s²]".into(),
                series(&|x| x.marker_acceleration),
            ),
            (
                angle.0,
                format!("{} [deg]", angle.0),
                series(&|x| x.attitude[angle.1].to_degrees()),
            ),
            ("power", "electrical power [W]".into(), series(&|x| x.power)),
        ];
        for (file, label, data) in plots {
            let path = dir.join(format!("{drm}_{file}.svg"));
            trace_svg(&path, &format!("{drm}: {label}"), &label, &data).map_err(|e| anyhow!(e))?;
        }
    }
    Ok(())
}
