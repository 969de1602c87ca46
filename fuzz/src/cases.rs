//! Runs N generated cases with proptest's strategies and shrinking, each case from its own
//! seed (`seed`, case index) so any case can be regenerated alone — to replay it, or to shrink
//! a crash in child processes ([`crate::child`]).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// Where and how many.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Cases to run.
    pub cases: u64,
    /// Seed of the run (the same seed gives the same cases).
    pub seed: u64,
    /// Index of the first case.
    pub first: u64,
    /// Stop after this long even if cases are left (`None`: run them all).
    pub time_limit: Option<Duration>,
    /// File rewritten with "seed case" before each case, so a crash or hang can be traced to
    /// its case by the process that started this one.
    pub current_file: Option<PathBuf>,
    /// Most shrinking steps for a failure.
    pub max_shrink_steps: u32,
    /// A case running longer than this is a hang: the process says which case and aborts
    /// (the parent sees the signal and can shrink the case in child processes).
    pub hang_after: Duration,
}

impl Plan {
    /// `cases` cases from `seed`, no time limit.
    pub fn new(cases: u64, seed: u64) -> Self {
        Self {
            cases,
            seed,
            first: 0,
            time_limit: None,
            current_file: None,
            max_shrink_steps: 4000,
            hang_after: Duration::from_secs(60),
        }
    }
}

/// The deterministic RNG of case `case` of a run seeded `seed`.
pub fn case_rng(seed: u64, case: u64) -> TestRng {
    let mut bytes = [0u8; 32];
    let mut z = seed ^ case.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    for chunk in bytes.chunks_mut(8) {
        // splitmix64
        z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut x = z;
        x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        chunk.copy_from_slice(&(x ^ (x >> 31)).to_le_bytes());
    }
    TestRng::from_seed(RngAlgorithm::ChaCha, &bytes)
}

/// The value tree of one case.
pub fn case_tree<S: Strategy>(strategy: &S, seed: u64, case: u64) -> S::Tree {
    let mut runner = TestRunner::new_with_rng(Config::default(), case_rng(seed, case));
    strategy
        .new_tree(&mut runner)
        .unwrap_or_else(|e| panic!("the strategy cannot generate case {case}: {e}"))
}

/// A failing case, shrunk.
#[derive(Debug)]
pub struct Failure<T> {
    /// Case index.
    pub case: u64,
    /// The value as generated.
    pub original: T,
    /// The smallest failing value the shrinker found.
    pub minimal: T,
    /// What the check said about the minimal value.
    pub message: String,
    /// Shrinking steps taken.
    pub shrink_steps: u32,
}

/// How a run went.
#[derive(Clone, Debug, Default)]
pub struct Outcome {
    /// Cases run.
    pub cases: u64,
    /// Wall time.
    pub elapsed: Duration,
}

/// Aborts the process when one case runs too long (a hang in the code under test).
struct Watchdog {
    state: std::sync::Arc<(std::sync::atomic::AtomicU64, std::sync::atomic::AtomicU64)>,
    epoch: Instant,
    done: std::sync::Arc<std::sync::atomic::AtomicBool>,
}

impl Watchdog {
    fn start(limit: Duration, seed: u64) -> Self {
        use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
        let epoch = Instant::now();
        let state = std::sync::Arc::new((AtomicU64::new(0), AtomicU64::new(0)));
        let done = std::sync::Arc::new(AtomicBool::new(false));
        let (s, d) = (state.clone(), done.clone());
        std::thread::spawn(move || {
            while !d.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(200));
                let since = epoch.elapsed().as_millis() as u64 - s.1.load(Ordering::Relaxed);
                if !d.load(Ordering::Relaxed) && since > limit.as_millis() as u64 {
                    eprintln!(
                        "HANG: case {} of seed {seed} has run for {} s; aborting",
                        s.0.load(Ordering::Relaxed),
                        since / 1000
                    );
                    std::process::abort();
                }
            }
        });
        Self { state, epoch, done }
    }

    fn case(&self, case: u64) {
        use std::sync::atomic::Ordering;
        self.state.0.store(case, Ordering::Relaxed);
        self.state
            .1
            .store(self.epoch.elapsed().as_millis() as u64, Ordering::Relaxed);
    }
}

impl Drop for Watchdog {
    fn drop(&mut self) {
        self.done.store(true, std::sync::atomic::Ordering::Relaxed);
    }
}

/// Shrinks the failing value of `tree` with `check`; returns the minimal failure.
pub fn shrink<T: Clone, Tr: ValueTree<Value = T>>(
    tree: &mut Tr,
    first_message: String,
    max_steps: u32,
    mut check: impl FnMut(&T) -> Result<(), String>,
) -> (T, String, u32) {
    let mut best = (tree.current(), first_message);
    let mut steps = 0;
    if !tree.simplify() {
        return (best.0, best.1, 0);
    }
    while steps < max_steps {
        steps += 1;
        let v = tree.current();
        match check(&v) {
            Err(m) => {
                best = (v, m);
                if !tree.simplify() {
                    break;
                }
            }
            Ok(()) => {
                if !tree.complicate() {
                    break;
                }
            }
        }
    }
    (best.0, best.1, steps)
}

/// Runs the plan's cases through `check`; the first failure is shrunk and returned.
pub fn run<S: Strategy>(
    strategy: &S,
    plan: &Plan,
    mut check: impl FnMut(&S::Value) -> Result<(), String>,
) -> Result<Outcome, Box<Failure<S::Value>>>
where
    S::Value: Clone,
{
    let started = Instant::now();
    let mut done = 0;
    let watch = Watchdog::start(plan.hang_after, plan.seed);
    for case in plan.first..plan.first + plan.cases {
        watch.case(case);
        if plan.time_limit.is_some_and(|l| started.elapsed() > l) {
            break;
        }
        if let Some(f) = &plan.current_file {
            let _ = std::fs::write(f, format!("{} {case}\n", plan.seed));
        }
        let mut tree = case_tree(strategy, plan.seed, case);
        let original = tree.current();
        if let Err(message) = check(&original) {
            let (minimal, message, shrink_steps) =
                shrink(&mut tree, message, plan.max_shrink_steps, &mut check);
            return Err(Box::new(Failure {
                case,
                original,
                minimal,
                message,
                shrink_steps,
            }));
        }
        done += 1;
    }
    drop(watch);
    if let Some(f) = &plan.current_file {
        let _ = std::fs::remove_file(f);
    }
    Ok(Outcome {
        cases: done,
        elapsed: started.elapsed(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::collection::vec;

    #[test]
    fn cases_are_reproducible_one_by_one_and_failures_shrink() {
        let s = vec(0u32..1000, 0..20);
        let a = case_tree(&s, 7, 123).current();
        let b = case_tree(&s, 7, 123).current();
        assert_eq!(a, b);
        assert_ne!(case_tree(&s, 7, 124).current(), a);
        // "No element above 500": the shrinker must end at one element just over the edge.
        let fail = run(&s, &Plan::new(1000, 1), |v| {
            if v.iter().any(|&x| x > 500) {
                Err("big".into())
            } else {
                Ok(())
            }
        })
        .unwrap_err();
        assert_eq!(fail.minimal, vec![501], "{fail:?}");
    }
}
