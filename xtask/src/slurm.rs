//! `cargo xtask slurm` — `trrex sweep` on a real Slurm cluster of one node, started here.
//!
//! 1. Installs Debian's `slurm-wlm` and `munge` with apt when `slurmctld`/`munged` are missing
//!    (needs root; Debian or Ubuntu);
//! 2. starts `munged` (as the `munge` user) unless it already answers, then `slurmctld` and
//!    `slurmd` with a configuration written into `target/slurm/` (this host as the only node,
//!    its cores and memory, free ports, state, spool, logs and pid files in that folder);
//! 3. runs each example study locally (`trrex sweep`), then submits it with
//!    `trrex sweep --slurm --submit` (an array job of several shards plus the dependent merge
//!    job), waits for both, and checks that the merged CSV equals the local one row by row;
//! 4. stops the daemons it started (by their pid files), also when a step fails.

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use anyhow::{bail, ensure, Context};

use crate::workspace;

/// Options of `cargo xtask slurm`.
#[derive(clap::Args, Default)]
pub struct Args {
    /// Leave the cluster running afterwards (stop it with `cargo xtask slurm --stop`).
    #[arg(long)]
    pub keep: bool,
    /// Stop a cluster left running by `--keep`, and do nothing else.
    #[arg(long, conflicts_with = "keep")]
    pub stop: bool,
}

/// The example studies submitted, with the number of array tasks for each.
const STUDIES: [(&str, usize); 2] = [
    ("scripts/studies/cylinder_peak_speed.toml", 3),
    ("scripts/studies/cylinder_max_slope.toml", 2),
];

/// Longest wait for the node to come up and for a study's jobs to finish.
const NODE_TIMEOUT: Duration = Duration::from_secs(60);
const JOB_TIMEOUT: Duration = Duration::from_secs(300);

/// Runs `cargo xtask slurm`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let dir = workspace::target().join("slurm");
    if args.stop {
        return Cluster::at(&dir).stop();
    }
    let t = Instant::now();
    install()?;
    let trrex = workspace::build_trrex()?;
    crate::fmu::run(&Default::default())?;
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir)?;
    let mut cluster = Cluster::at(&dir);
    cluster.keep = args.keep;
    cluster.start()?;
    eprintln!(
        "xtask slurm: one-node cluster up ({:.1} s so far)",
        t.elapsed().as_secs_f64()
    );
    for (study, tasks) in STUDIES {
        check_study(&cluster, &trrex, &workspace::root().join(study), tasks)?;
    }
    eprintln!(
        "xtask slurm: every study gave the same CSV on Slurm as locally ({:.1} s in all)",
        t.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Output of a command, failing with its stderr when it does not succeed.
fn capture(cmd: &mut Command) -> anyhow::Result<String> {
    let out = cmd
        .output()
        .with_context(|| format!("cannot start {cmd:?}"))?;
    ensure!(
        out.status.success(),
        "{cmd:?} failed ({}): {}{}",
        out.status,
        String::from_utf8_lossy(&out.stderr).trim(),
        String::from_utf8_lossy(&out.stdout).trim()
    );
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

fn on_path(program: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {program}")])
        .output()
        .is_ok_and(|o| o.status.success())
}

fn is_root() -> bool {
    capture(Command::new("id").arg("-u")).is_ok_and(|s| s.trim() == "0")
}

/// Installs slurm-wlm and munge with apt when their daemons are missing.
fn install() -> anyhow::Result<()> {
    let needed = [
        "slurmctld",
        "slurmd",
        "sbatch",
        "scontrol",
        "sinfo",
        "munged",
    ];
    if needed.iter().all(|p| on_path(p)) {
        return Ok(());
    }
    ensure!(
        is_root(),
        "Slurm is not installed and installing it needs root: run `apt-get install slurm-wlm \
         munge` (Debian/Ubuntu) as root, then `cargo xtask slurm` again"
    );
    ensure!(
        on_path("apt-get"),
        "Slurm is not installed and there is no apt-get here"
    );
    eprintln!("xtask slurm: installing slurm-wlm and munge (apt-get)");
    let apt = |args: &[&str]| {
        let mut c = Command::new("apt-get");
        c.args(args).env("DEBIAN_FRONTEND", "noninteractive");
        capture(&mut c)
    };
    let install = [
        "install",
        "-y",
        "-q",
        "--no-install-recommends",
        "slurm-wlm",
        "munge",
    ];
    if apt(&install).is_err() {
        apt(&["update", "-q"])?;
        apt(&install)?;
    }
    for p in needed {
        ensure!(
            on_path(p),
            "{p} is still missing after installing slurm-wlm and munge"
        );
    }
    Ok(())
}

/// A one-node cluster whose files are all in `dir`.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
    started: Vec<(&'static str, PathBuf)>,
    keep: bool,
}

impl Cluster {
    fn at(dir: &Path) -> Self {
        Self {
            dir: dir.to_path_buf(),
            conf: dir.join("slurm.conf"),
            started: Vec::new(),
            keep: false,
        }
    }

    /// A Slurm client command pointed at this cluster.
    fn cmd(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    fn start(&mut self) -> anyhow::Result<()> {
        self.start_munge()?;
        let host = capture(Command::new("hostname").arg("-s"))?
            .trim()
            .to_string();
        ensure!(!host.is_empty(), "hostname -s printed nothing");
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let mem_mb = total_memory_mb()?.saturating_sub(1024).max(256);
        let (ctld_port, d_port) = (free_port()?, free_port()?);
        for sub in ["state", "spool", "logs"] {
            std::fs::create_dir_all(self.dir.join(sub))?;
        }
        let d = self.dir.display();
        let conf = format!(
            "# Written by cargo xtask slurm: a one-node cluster on this machine.\n\
             ClusterName=trrex\nSlurmctldHost={host}\nSlurmctldPort={ctld_port}\nSlurmdPort={d_port}\n\
             SlurmUser=root\nSlurmdUser=root\nAuthType=auth/munge\nCredType=cred/munge\n\
             ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n\
             JobAcctGatherType=jobacct_gather/none\nSelectType=select/cons_tres\n\
             SelectTypeParameters=CR_CPU\nReturnToService=2\nMpiDefault=none\nMinJobAge=600\n\
             StateSaveLocation={d}/state\nSlurmdSpoolDir={d}/spool\n\
             SlurmctldPidFile={d}/slurmctld.pid\nSlurmdPidFile={d}/slurmd.pid\n\
             SlurmctldLogFile={d}/logs/slurmctld.log\nSlurmdLogFile={d}/logs/slurmd.log\n\
             NodeName={host} CPUs={cpus} RealMemory={mem_mb} State=UNKNOWN\n\
             PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP\n"
        );
        std::fs::write(&self.conf, conf)?;
        for daemon in ["slurmctld", "slurmd"] {
            capture(self.cmd(daemon).arg("-f").arg(&self.conf))
                .with_context(|| format!("starting {daemon} (log in {d}/logs/{daemon}.log)"))?;
            self.started
                .push((daemon, self.dir.join(format!("{daemon}.pid"))));
        }
        let t = Instant::now();
        loop {
            let state = capture(self.cmd("sinfo").args(["-h", "-o", "%T"])).unwrap_or_default();
            if state.trim() == "idle" {
                return Ok(());
            }
            if t.elapsed() > NODE_TIMEOUT {
                bail!(
                    "the node is '{}' after {NODE_TIMEOUT:?}, not idle (logs in {d}/logs/)",
                    state.trim()
                );
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    /// Starts munged (as the munge user, with a key) unless a munged already answers.
    fn start_munge(&mut self) -> anyhow::Result<()> {
        let answers = || {
            Command::new("sh")
                .args(["-c", "munge -n | unmunge"])
                .output()
                .is_ok_and(|o| o.status.success())
        };
        if answers() {
            return Ok(());
        }
        let key = Path::new("/etc/munge/munge.key");
        if !key.exists() {
            capture(
                Command::new("mungekey")
                    .args(["--create", "--keyfile"])
                    .arg(key),
            )
            .or_else(|_| capture(&mut Command::new("create-munge-key")))
            .context("creating /etc/munge/munge.key")?;
            capture(Command::new("chown").args(["munge:munge"]).arg(key))?;
            capture(Command::new("chmod").args(["0400"]).arg(key))?;
        }
        for d in ["/run/munge", "/var/log/munge", "/var/lib/munge"] {
            std::fs::create_dir_all(d)?;
            capture(Command::new("chown").args(["munge:munge", d]))?;
        }
        capture(Command::new("runuser").args(["-u", "munge", "--", "munged"]))
            .context("starting munged")?;
        self.started
            .push(("munged", PathBuf::from("/run/munge/munged.pid")));
        let t = Instant::now();
        while !answers() {
            ensure!(t.elapsed() < NODE_TIMEOUT, "munged does not answer");
            std::thread::sleep(Duration::from_millis(100));
        }
        Ok(())
    }

    /// Stops the daemons started (or, for `--stop`, those whose pid files are in `dir`).
    fn stop(&self) -> anyhow::Result<()> {
        let mut daemons = self.started.clone();
        if daemons.is_empty() {
            for daemon in ["slurmd", "slurmctld"] {
                daemons.push((daemon, self.dir.join(format!("{daemon}.pid"))));
            }
        }
        for (name, pid_file) in daemons.iter().rev() {
            let Ok(pid) = std::fs::read_to_string(pid_file) else {
                continue;
            };
            let pid = pid.trim().to_string();
            if pid.is_empty() || !pid.chars().all(|c| c.is_ascii_digit()) {
                continue;
            }
            let _ = Command::new("kill").args(["-TERM", &pid]).status();
            let t = Instant::now();
            while Path::new(&format!("/proc/{pid}")).exists()
                && t.elapsed() < Duration::from_secs(10)
            {
                std::thread::sleep(Duration::from_millis(50));
            }
            eprintln!("xtask slurm: stopped {name} (pid {pid})");
        }
        Ok(())
    }

    /// Job state of each task of a job (`scontrol show job`: one `JobState=` per task).
    fn job_states(&self, id: &str) -> anyhow::Result<Vec<String>> {
        let text = capture(self.cmd("scontrol").args(["show", "job", id]))?;
        Ok(text
            .split_whitespace()
            .filter_map(|w| w.strip_prefix("JobState="))
            .map(String::from)
            .collect())
    }

    /// Waits for every task of job `id` to end; fails unless all COMPLETED.
    fn wait(&self, id: &str, what: &str) -> anyhow::Result<()> {
        let t = Instant::now();
        loop {
            let states = self.job_states(id)?;
            let running = states.iter().any(|s| {
                matches!(
                    s.as_str(),
                    "PENDING" | "RUNNING" | "CONFIGURING" | "COMPLETING"
                )
            });
            if !states.is_empty() && !running {
                ensure!(
                    states.iter().all(|s| s == "COMPLETED"),
                    "{what} job {id} ended {states:?} (logs in {})",
                    self.dir.display()
                );
                return Ok(());
            }
            ensure!(
                t.elapsed() < JOB_TIMEOUT,
                "{what} job {id} still {states:?} after {JOB_TIMEOUT:?}"
            );
            std::thread::sleep(Duration::from_millis(200));
        }
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if self.keep {
            eprintln!(
                "xtask slurm: cluster left running (SLURM_CONF={}); `cargo xtask slurm --stop` stops it",
                self.conf.display()
            );
        } else if !self.started.is_empty() {
            let _ = self.stop();
        }
    }
}

fn total_memory_mb() -> anyhow::Result<u64> {
    let info = std::fs::read_to_string("/proc/meminfo")?;
    let kb = info
        .lines()
        .find_map(|l| l.strip_prefix("MemTotal:"))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse::<u64>().ok())
        .context("no MemTotal in /proc/meminfo")?;
    Ok(kb / 1024)
}

/// A TCP port nobody listens on now.
fn free_port() -> anyhow::Result<u16> {
    Ok(TcpListener::bind("127.0.0.1:0")?.local_addr()?.port())
}

/// Runs `study` locally and as a Slurm array job of `tasks` shards; the CSVs must be equal.
fn check_study(cluster: &Cluster, trrex: &Path, study: &Path, tasks: usize) -> anyhow::Result<()> {
    let name = study.file_stem().unwrap_or_default().to_string_lossy();
    let local = cluster.dir.join(format!("{name}.local.csv"));
    let merged = cluster.dir.join(format!("{name}.csv"));
    let t = Instant::now();
    capture(
        Command::new(trrex)
            .arg("sweep")
            .arg(study)
            .arg("--out")
            .arg(&local),
    )?;
    let local_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let ids = capture(
        cluster
            .cmd(trrex.to_str().context("trrex path is not UTF-8")?)
            .arg("sweep")
            .arg(study)
            .arg("--out")
            .arg(&merged)
            .args(["--slurm", "--submit", "--shards", &tasks.to_string()])
            .current_dir(&cluster.dir),
    )?;
    let ids: Vec<&str> = ids.split_whitespace().collect();
    let [array, merge] = ids[..] else {
        bail!("trrex sweep --submit printed {ids:?}, not two job ids");
    };
    cluster.wait(array, "array")?;
    cluster.wait(merge, "merge")?;
    let slurm_s = t.elapsed().as_secs_f64();
    let a = std::fs::read_to_string(&local)?;
    let b = std::fs::read_to_string(&merged)
        .with_context(|| format!("the merge job wrote no {}", merged.display()))?;
    for (i, (x, y)) in a.lines().zip(b.lines()).enumerate() {
        ensure!(
            x == y,
            "{name}: line {} differs\n  local: {x}\n  slurm: {y}",
            i + 1
        );
    }
    ensure!(
        a == b,
        "{name}: the local run has {} lines, the merged Slurm result {}",
        a.lines().count(),
        b.lines().count()
    );
    eprintln!(
        "xtask slurm: {name}: {} rows equal (local {local_s:.1} s; Slurm array of {tasks} tasks + merge job {slurm_s:.1} s)",
        a.lines().count() - 1
    );
    Ok(())
}
