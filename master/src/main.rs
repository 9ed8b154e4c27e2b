//! `master` command line: `run`, `check`, `info`. Parses arguments, nothing else.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use master::coupling::{Algorithm, Master};
use master::fmu::Fmu;
use master::results::{ResultWriter, write_summary};
use master::ssp::{Overrides, Record, Scene, SceneSettings, parse_iteration};

#[derive(Parser, Debug)]
#[command(
    name = "master",
    version,
    about = "FMI 3.0 / 2.0 co-simulation master for SSP scenes"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Copy, Clone, Debug, ValueEnum)]
enum AlgArg {
    Jacobi,
    GaussSeidel,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Run a scene (.ssp archive, folder with SystemStructure.ssd, or .ssd file).
    Run {
        /// The scene.
        scene: PathBuf,
        /// Stop time (s); default: the scene's DefaultExperiment.
        #[arg(long)]
        stop_time: Option<f64>,
        /// Macro step (s); initial step when adaptive.
        #[arg(long)]
        step: Option<f64>,
        /// Coupling algorithm.
        #[arg(long, value_enum)]
        algorithm: Option<AlgArg>,
        /// Input extrapolation order (0, 1, 2).
        #[arg(long)]
        extrapolation: Option<usize>,
        /// Iteration: none, fixed-point, aitken, iqn-ils.
        #[arg(long)]
        iteration: Option<String>,
        /// Adaptive macro step.
        #[arg(long)]
        adaptive: bool,
        /// What to record: all-outputs, connected, or "comp.var comp.var".
        #[arg(long)]
        record: Option<String>,
        /// Output folder.
        #[arg(long, default_value = "results")]
        out: PathBuf,
        /// Echo every FMU log message.
        #[arg(long)]
        fmu_log: bool,
        /// Threads for the units' doStep in Jacobi steps (default 1 or the scene's setting).
        #[arg(long)]
        threads: Option<usize>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Parameter or input start value replacing the scene's: comp.var=value
        /// (repeatable).
        #[arg(long = "set", value_name = "COMP.VAR=VALUE")]
        set: Vec<String>,
        /// Master setting replacing the scene annotation's, by its attribute name:
        /// errTolRel=1e-3, minStep=1e-6, maxIterations=20, ... (repeatable).
        #[arg(long = "setting", value_name = "NAME=VALUE")]
        setting: Vec<String>,
    },
    /// Validate a scene without running it.
    Check {
        /// The scene.
        scene: PathBuf,
    },
    /// List an FMU's variables with units.
    Info {
        /// The .fmu file.
        fmu: PathBuf,
    },
}

static PROGRESS_MILLI: AtomicU64 = AtomicU64::new(0);
static STOP_TIME_BITS: AtomicU64 = AtomicU64::new(0);
static START_TIME_BITS: AtomicU64 = AtomicU64::new(0);

fn on_progress(t: f64) {
    let t0 = f64::from_bits(START_TIME_BITS.load(Ordering::Relaxed));
    let t1 = f64::from_bits(STOP_TIME_BITS.load(Ordering::Relaxed));
    let f = if t1 > t0 {
        ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
    } else {
        1.0
    };
    PROGRESS_MILLI.store((f * 1000.0) as u64, Ordering::Relaxed);
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match real_main(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

fn print_info(path: &std::path::Path, f: &Fmu) -> std::io::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let md = &f.md;
    writeln!(
        out,
        "{}: FMI {:?}, model '{}', identifier '{}'",
        path.display(),
        md.version,
        md.model_name,
        md.model_identifier
    )?;
    writeln!(
        out,
        "capabilities: getSetState={} serializeState={} variableStep={} interpolateInputs={}",
        md.can_get_set_state,
        md.can_serialize_state,
        md.can_handle_variable_step,
        md.can_interpolate_inputs
    )?;
    let de = &md.default_experiment;
    writeln!(
        out,
        "default experiment: start={:?} stop={:?} step={:?} tol={:?}",
        de.start_time, de.stop_time, de.step_size, de.tolerance
    )?;
    writeln!(
        out,
        "{:<28} {:>6} {:<8} {:<20} {:<11} {:<10} {:<12} description",
        "name", "vr", "type", "causality", "variability", "unit", "start"
    )?;
    for v in &md.variables {
        let dims = if v.dims.is_empty() {
            String::new()
        } else {
            format!("[{}]", md.len_of(v))
        };
        let start: String = v.start.as_deref().unwrap_or("-").chars().take(12).collect();
        writeln!(
            out,
            "{:<28} {:>6} {:<8} {:<20} {:<11} {:<10} {:<12} {}",
            format!("{}{dims}", v.name),
            v.vr,
            format!("{:?}", v.ty),
            format!("{:?}", v.causality),
            format!("{:?}", v.variability),
            v.unit.as_deref().unwrap_or("-"),
            start,
            v.description
        )?;
    }
    out.flush()
}

fn real_main(cli: Cli) -> Result<ExitCode> {
    match cli.cmd {
        Cmd::Info { fmu } => {
            let f = Fmu::load_description(&fmu)?;
            match print_info(&fmu, &f) {
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(ExitCode::SUCCESS),
                r => {
                    r.context("writing to stdout")?;
                    Ok(ExitCode::SUCCESS)
                }
            }
        }
        Cmd::Check { scene } => {
            let mut s = Scene::load(&scene)?;
            let plan = s.check()?;
            for w in &s.warnings {
                eprintln!("warning: {w}");
            }
            println!(
                "{}: OK ({} components, {} FMUs, {} connections)",
                scene.display(),
                s.components.len(),
                plan.fmus.len(),
                plan.connections.len()
            );
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Run {
            scene,
            stop_time,
            step,
            algorithm,
            extrapolation,
            iteration,
            adaptive,
            record,
            out,
            fmu_log,
            threads,
            quiet,
            set,
            setting,
        } => {
            let pairs = |list: &[String], flag: &str, what: &str| {
                list.iter()
                    .map(|kv| {
                        kv.split_once('=')
                            .map(|(k, v)| (k.trim().to_string(), v.to_string()))
                            .ok_or_else(|| anyhow::anyhow!("--{flag} {kv}: expected {what}=value"))
                    })
                    .collect::<Result<Vec<_>>>()
            };
            let params = pairs(&set, "set", "comp.var")?;
            let cli_settings = SceneSettings::from_pairs(&pairs(&setting, "setting", "name")?)?;
            let iteration = iteration
                .map(|s| parse_iteration(&s))
                .transpose()
                .map_err(anyhow::Error::msg)?;
            let record = record.map(|r| match r.as_str() {
                "all-outputs" => Record::AllOutputs,
                "connected" => Record::Connected,
                l => Record::List(l.split_whitespace().map(str::to_string).collect()),
            });
            let ov = Overrides {
                stop: stop_time,
                step,
                algorithm: algorithm.map(|a| match a {
                    AlgArg::Jacobi => Algorithm::Jacobi,
                    AlgArg::GaussSeidel => Algorithm::GaussSeidel,
                }),
                extrapolation,
                iteration,
                adaptive: adaptive.then_some(true),
                record,
                fmu_log,
                threads,
                params,
            };
            let mut s = Scene::load(&scene)?;
            s.settings.overlay(cli_settings);
            let (sys, settings) = s.build(&ov)?;
            for w in &s.warnings {
                eprintln!("warning: {w}");
            }
            let mut writer = ResultWriter::create(&out, &sys.signals)?;
            writer.on_progress = Some(on_progress);
            START_TIME_BITS.store(settings.start.to_bits(), Ordering::Relaxed);
            STOP_TIME_BITS.store(settings.stop.to_bits(), Ordering::Relaxed);
            let stop_flag = Arc::new(AtomicBool::new(false));
            {
                let f = stop_flag.clone();
                ctrlc::set_handler(move || f.store(true, Ordering::Relaxed))
                    .context("installing the Ctrl-C handler")?;
            }
            let mut m = Master::new(sys, settings.clone())?;
            m.set_stop_flag(stop_flag);
            // progress bar, shown once the run has lasted a second
            let done = Arc::new(AtomicBool::new(false));
            let bar_thread = (!quiet).then(|| {
                let done = done.clone();
                std::thread::spawn(move || {
                    let t0 = std::time::Instant::now();
                    let mut bar: Option<indicatif::ProgressBar> = None;
                    while !done.load(Ordering::Relaxed) {
                        std::thread::sleep(std::time::Duration::from_millis(100));
                        if bar.is_none() && t0.elapsed().as_secs_f64() > 1.0 {
                            let b = indicatif::ProgressBar::new(1000);
                            b.set_style(
                                indicatif::ProgressStyle::with_template(
                                    "{elapsed_precise} [{bar:40}] {percent}% eta {eta}",
                                )
                                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                            );
                            bar = Some(b);
                        }
                        if let Some(b) = &bar {
                            b.set_position(PROGRESS_MILLI.load(Ordering::Relaxed));
                        }
                    }
                    if let Some(b) = bar {
                        b.finish_and_clear();
                    }
                })
            });
            let result = m.run(&mut writer);
            done.store(true, Ordering::Relaxed);
            if let Some(h) = bar_thread {
                let _ = h.join();
            }
            writer.flush()?;
            let stats = m.stats().clone();
            let err = result.as_ref().err().map(|e| e.to_string());
            write_summary(&out, &scene, &settings, &stats, &s.warnings, err.as_deref())?;
            let stats = result?;
            eprintln!(
                "{} steps ({} rejected, {} discarded, {} iterations) to t = {}, wall {:.3} s (master {:.3} s); results in {}",
                stats.steps,
                stats.rejected,
                stats.discarded,
                stats.iterations,
                stats.t_end,
                stats.total_wall,
                stats.master_wall,
                out.display()
            );
            if stats.interrupted {
                eprintln!(
                    "interrupted: results are complete up to t = {}",
                    stats.t_end
                );
                return Ok(ExitCode::from(130));
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
