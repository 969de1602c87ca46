//! The simulation campaign of `trrex trade`: for every architecture, the searches and runs
//! whose figures fill the trade's raw tables, run through `lunar_rover.fmu` in parallel.
//!
//! Per architecture (the thesis's ch. 5 figures; search settings ours where it is silent):
//! - DRM1 and DRM2 critical-speed searches; their first run, at the nominal speed (0.5 and
//!   0.1 m/s), gives the DRM's other figures (acceleration, pitch or roll RMS, powers);
//! - DRM3: the minimum-steering-radius search at 1 m/s, the slip-stability search (critical
//!   speed on the 6 m circle), and one 6 m circle at 1 m/s, not stopped when it leaves
//!   `[R/2, 2R]`, for the radial position error;
//! - the mass (the FMU's `mass` output, read by every run).
//!
//! A search in which no run completes is scored with half its slowest speed (or twice its
//! largest radius), so the trade can still normalise; each such stand-in is listed in
//! `report.md`. The searches (20 for four architectures) are the parallel tasks: each runs its
//! runs one after another, in its own FMU instances.

use std::fmt::Write as _;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use super::simulate::{self, critical_speed_by, min_steering_radius_by, Mission, Outcome, Run};
use crate::fmi::instance::Fmu;

/// The searches' settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// DRM1 search: first (nominal) speed, step, last (m/s).
    pub drm1: (f64, f64, f64),
    /// DRM2 search (the thesis runs DRM2 at 0.1 m/s).
    pub drm2: (f64, f64, f64),
    /// DRM3 slip-stability search on the position-error circle.
    pub slip: (f64, f64, f64),
    /// DRM3 speed (m/s, thesis 1 m/s).
    pub drm3_speed: f64,
    /// DRM3 target radius of the position-error run (m).
    pub target_radius: f64,
    /// Decreasing radii of the minimum-steering-radius search (m).
    pub radii: Vec<f64>,
}

impl Settings {
    /// The trade's searches (`quick`: coarse steps and four radii, a quick look).
    pub fn new(quick: bool) -> Self {
        if quick {
            Self {
                drm1: (0.5, 0.3, 2.0),
                drm2: (0.1, 0.3, 1.6),
                slip: (1.0, 0.3, 2.5),
                drm3_speed: 1.0,
                target_radius: 6.0,
                radii: vec![6.0, 4.0, 2.0, 1.0],
            }
        } else {
            Self {
                drm1: (0.5, 0.1, 2.5),
                drm2: (0.1, 0.1, 2.0),
                slip: (1.0, 0.1, 3.0),
                drm3_speed: 1.0,
                target_radius: 6.0,
                radii: vec![10.0, 8.0, 7.0, 6.0, 5.0, 4.0, 3.0, 2.5, 2.0, 1.5, 1.0, 0.75],
            }
        }
    }
}

/// Everything simulated for one architecture.
#[derive(Clone, Debug)]
pub struct Simulated {
    /// Architecture name.
    pub name: String,
    /// Total mass (kg).
    pub mass: f64,
    /// DRM1 critical speed (m/s).
    pub drm1_speed: f64,
    /// The DRM1 run at the nominal speed.
    pub drm1: Run,
    /// DRM2 critical speed (m/s).
    pub drm2_speed: f64,
    /// The DRM2 run at the nominal speed.
    pub drm2: Run,
    /// Minimum steering radius (m).
    pub min_radius: f64,
    /// Slip stability: critical speed on the target circle (m/s).
    pub slip_speed: f64,
    /// The target circle at the DRM3 speed.
    pub circle: Run,
    /// Every run made.
    pub runs: Vec<Run>,
    /// Searches in which no run completed, and the value scored instead.
    pub notes: Vec<String>,
}

impl Simulated {
    /// What the report's comparison with the thesis needs.
    pub fn summary(&self, s: &Settings) -> super::compare::Summary {
        let failure = |r: &Run| match &r.outcome {
            Outcome::Completed => None,
            Outcome::Failed(w) => Some(w.clone()),
        };
        super::compare::Summary {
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
    pub fn figure(&self, drm: &str, criterion: &str) -> Option<f64> {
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

/// One parallel task of the campaign.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Task {
    Drm1,
    Drm2,
    Slip,
    Radius,
    Circle,
}

const TASKS: [Task; 5] = [
    Task::Drm1,
    Task::Drm2,
    Task::Slip,
    Task::Radius,
    Task::Circle,
];

/// What a task found: its figure (None for the plain circle) and runs.
type Found = (Option<f64>, Vec<Run>);

/// Runs the campaign for `architectures` (names, in the FMU's `architecture` order 1, 2, …)
/// on up to `jobs` threads; `progress(done, total)` after each task.
pub fn run(
    fmu: &Fmu,
    architectures: &[String],
    settings: &Settings,
    jobs: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<Simulated>, String> {
    let tasks: Vec<(usize, Task)> = (0..architectures.len())
        .flat_map(|a| TASKS.iter().map(move |&t| (a, t)))
        .collect();
    let done = AtomicUsize::new(0);
    let one = |&(a, task): &(usize, Task)| -> Result<Found, String> {
        let name = &architectures[a];
        let index = a as i32 + 1;
        let at = |mission: Mission, strict: bool| {
            move |v: f64| simulate::run(fmu, name, index, mission, v, strict)
        };
        let circle = Mission::Drm3 {
            radius: settings.target_radius,
        };
        let s = settings;
        let found = match task {
            Task::Drm1 => critical_speed_by(at(Mission::Drm1, true), s.drm1.0, s.drm1.1, s.drm1.2),
            Task::Drm2 => critical_speed_by(at(Mission::Drm2, true), s.drm2.0, s.drm2.1, s.drm2.2),
            Task::Slip => critical_speed_by(at(circle, true), s.slip.0, s.slip.1, s.slip.2),
            Task::Radius => min_steering_radius_by(
                |radius| {
                    simulate::run(
                        fmu,
                        name,
                        index,
                        Mission::Drm3 { radius },
                        s.drm3_speed,
                        true,
                    )
                },
                &s.radii,
            ),
            Task::Circle => at(circle, false)(s.drm3_speed).map(|r| (None, vec![r])),
        };
        progress(done.fetch_add(1, Ordering::Relaxed) + 1, tasks.len());
        found
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .thread_name(|i| format!("trade-{i}"))
        .build()
        .map_err(|e| format!("cannot start {jobs} threads: {e}"))?;
    let found: Vec<Result<Found, String>> =
        pool.install(|| tasks.par_iter().with_max_len(1).map(one).collect());
    let mut found = found.into_iter();
    architectures
        .iter()
        .map(|name| {
            let mut next = || found.next().expect("five tasks per architecture");
            let (drm1, drm2, slip, radius, circle) = (next()?, next()?, next()?, next()?, next()?);
            Ok(assemble(name, settings, drm1, drm2, slip, radius, circle))
        })
        .collect()
}

/// One architecture's figures from its five tasks.
#[allow(clippy::too_many_arguments)]
fn assemble(
    name: &str,
    s: &Settings,
    (v1, r1): Found,
    (v2, r2): Found,
    (v4, r4): Found,
    (radius, r3): Found,
    (_, circle): Found,
) -> Simulated {
    let mut notes = Vec::new();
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
    let drm1_speed = speed_or_note("DRM1 critical speed", v1, &r1);
    let drm2_speed = speed_or_note("DRM2 critical speed", v2, &r2);
    let slip_speed = speed_or_note("DRM3 slip stability", v4, &r4);
    let min_radius = radius.unwrap_or_else(|| {
        let largest = s.radii.iter().copied().fold(0.0, f64::max);
        notes.push(format!(
            "{name} minimum steering radius: no 360° turn completed down from {largest} m; scored as {} m",
            2.0 * largest
        ));
        2.0 * largest
    });
    let (drm1, drm2, circle_run) = (r1[0].clone(), r2[0].clone(), circle[0].clone());
    let mut runs = r1;
    runs.extend(r2);
    runs.extend(r4);
    runs.extend(r3);
    runs.extend(circle);
    Simulated {
        name: name.into(),
        mass: drm1.mass,
        drm1_speed,
        drm1,
        drm2_speed,
        drm2,
        min_radius,
        slip_speed,
        circle: circle_run,
        runs,
        notes,
    }
}

/// `runs.csv`: every run, its speed and outcome.
pub fn runs_csv(sims: &[Simulated]) -> String {
    let mut s = String::from("architecture,mission,radius_m,speed_m_s,outcome,simulated_s\n");
    for sim in sims {
        for r in &sim.runs {
            let (mission, radius) = r.mission.label();
            let outcome = match &r.outcome {
                Outcome::Completed => "completed".to_string(),
                Outcome::Failed(why) => format!("failed: {}", why.replace(',', ";")),
            };
            let _ = writeln!(
                s,
                "{},{mission},{radius},{:.2},{outcome},{:.2}",
                sim.name,
                r.speed,
                r.samples.last().map_or(0.0, |x| x.t)
            );
        }
    }
    s
}

/// How the runs were made, for the end of `report.md`.
pub fn footer(sims: &[Simulated], settings: &Settings, quick: bool, started: Instant) -> String {
    let runs: usize = sims.iter().map(|x| x.runs.len()).sum();
    format!(
        "Every run went through `lunar_rover.fmu` (FMI 2.0 co-simulation, 20 ms communication \
         steps), driven by `trrex` over the FMI C API as any importer would drive it \
         (runtime/src/trade/simulate.rs: drivers and failure criteria); `runs.csv` lists every \
         run and how it ended. Searches ({}): DRM1 speeds {:?}, DRM2 {:?}, slip stability on \
         the {} m circle {:?} (first, step, last m/s); radii {:?} m at {} m/s. {runs} runs in \
         {:.0} s of wall time.",
        if quick { "quick" } else { "full" },
        settings.drm1,
        settings.drm2,
        settings.target_radius,
        settings.slip,
        settings.radii,
        settings.drm3_speed,
        started.elapsed().as_secs_f64()
    )
}
