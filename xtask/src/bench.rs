//! `cargo xtask bench`: the criterion benchmarks of `benches/`, and in the
//! same run the peers a user would pick instead of driving the FMU natively,
//! on one maneuver, at one tolerance, on one output grid; the table of all of
//! them with the performance targets, printed and written to `BENCHMARKS.md`,
//! and the scaling figure `benches/scaling.png`; then the batch runner's
//! part ([`crate::batch_bench`]), which writes the section "Batch studies"
//! (`--only batch` runs that part alone), and the comparison with the same
//! model and integrator in plain C ([`crate::c_peer`]), which writes the
//! section "Against the same algorithm in C" (`--only c` runs that part
//! alone).
//!
//! The maneuver is the 60 s sine steer of the targets: 0.03 rad at 0.5 Hz
//! from 20 m/s in third gear with the pedal at 0.3, communication step 1 ms,
//! tolerance 1e-6. The native driver here loads the packaged binary from the
//! archive (as an importer does), sets the steering angle before each
//! `fmi2DoStep` and reads every output after it; each figure is the median
//! of several runs.

use std::fmt::Write as _;
use std::fs;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

use crate::fmi2_types::*;

use crate::batch_bench;
use crate::c_peer;
use crate::fmus;
use crate::package;
use crate::packaged_fmu::*;
use crate::process;
use crate::python_env;
use crate::work_precision;
use crate::workspace::Workspace;

/// Runs of each peer and each point of the scaling sweeps, of which the median counts.
pub const DEFAULT_RUNS: usize = 5;

/// The maneuver: duration [s], communication step [s], tolerance.
const DURATION: f64 = 60.0;
const STEP: f64 = 1e-3;
const TOLERANCE: f64 = 1e-6;
const AMPLITUDE: f64 = 0.03;
const FREQUENCY: f64 = 0.5;
const SPEED: f64 = 20.0;
const GEAR: i32 = 3;
const PEDAL: f64 = 0.3;

/// The scaling sweeps run a shorter sine steer of this many seconds.
const SWEEP_DURATION: f64 = 10.0;
const SWEEP_STEPS: [f64; 10] = [1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2, 1e-1];
const SWEEP_TOLERANCES: [f64; 7] = [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10];
/// The communication step of the tolerance sweep: long enough that the
/// integrator's own step size, not the communication step, sets the cost
/// (at 1 ms, one integrator step per communication step meets every
/// tolerance down to 1e-10).
const SWEEP_TOLERANCE_STEP: f64 = 0.1;

/// The criterion benchmarks and their ids under the criterion directory.
const RHS_PACEJKA: &str = "right_hand_side/Pacejka";
const RHS_AT: &str = "right_hand_side/AT";
const RHS_PACEJKA_FROM_INPUTS: &str = "right_hand_side/Pacejka_from_inputs";
const RHS_AT_FROM_INPUTS: &str = "right_hand_side/AT_from_inputs";
const CRUISING_1MS: &str = "fmi2_do_step/cruising_1ms";
const CRITERION_TABLE: [(&str, &str); 19] = [
    (RHS_PACEJKA, "right-hand side, Pacejka (per stage)"),
    (RHS_AT, "right-hand side, AT (per stage)"),
    (
        RHS_PACEJKA_FROM_INPUTS,
        "right-hand side, Pacejka, from the inputs",
    ),
    (RHS_AT_FROM_INPUTS, "right-hand side, AT, from the inputs"),
    (CRUISING_1MS, "fmi2DoStep 1 ms + fmi2GetReal, cruising"),
    (
        "fmi2_do_step/cruising_10ms",
        "fmi2DoStep 10 ms + fmi2GetReal, cruising",
    ),
    (
        "fmi2_do_step/cornering_at_the_grip_limit_1ms",
        "fmi2DoStep 1 ms + fmi2GetReal, cornering at the grip limit",
    ),
    (
        "fmi2_do_step/cornering_at_the_grip_limit_10ms",
        "fmi2DoStep 10 ms + fmi2GetReal, cornering at the grip limit",
    ),
    (
        "fmi2_do_step/low_speed_1ms",
        "fmi2DoStep 1 ms + fmi2GetReal, low speed (0.6 m/s)",
    ),
    (
        "fmi2_do_step/low_speed_10ms",
        "fmi2DoStep 10 ms + fmi2GetReal, low speed (0.6 m/s)",
    ),
    (
        "maneuver_60s_1ms/double_lane_change",
        "60 s double lane change at 1 ms, in-process",
    ),
    (
        "maneuver_60s_1ms/sine_steer",
        "60 s sine steer at 1 ms, in-process",
    ),
    (
        "instantiate_initialise_free",
        "instantiate + initialise + free",
    ),
    (
        "model_exchange/right_hand_side_Pacejka",
        "Model Exchange: fmi2SetTime + fmi2SetContinuousStates + fmi2GetDerivatives, Pacejka",
    ),
    (
        "model_exchange/right_hand_side_AT",
        "Model Exchange: fmi2SetTime + fmi2SetContinuousStates + fmi2GetDerivatives, AT",
    ),
    (
        "model_exchange/event_indicator_Pacejka",
        "Model Exchange: fmi2GetEventIndicators (both), Pacejka",
    ),
    (
        "model_exchange/jacobian_column_Pacejka",
        "Model Exchange: fmi2GetDirectionalDerivative, 6 derivatives by 1 known, Pacejka",
    ),
    (
        "model_exchange/jacobian_10_columns_Pacejka",
        "Model Exchange: the Jacobian of the 6 derivatives by 6 states and 4 inputs, column by column, Pacejka",
    ),
    (
        "model_exchange/jacobian_10_columns_AT",
        "Model Exchange: the same Jacobian, AT",
    ),
];

/// What `cargo xtask bench` was asked to run.
#[derive(Debug, PartialEq)]
pub struct Options {
    /// Runs of each peer, of which the median counts.
    pub runs: usize,
    /// The batch part alone (`--only batch`).
    pub only_batch: bool,
    /// The comparison with the C code alone (`--only c`).
    pub only_c: bool,
    /// The work-precision diagram alone (`--only work-precision`).
    pub only_work_precision: bool,
}

/// `[--runs N] [--only batch|c|work-precision]`, in any order.
pub fn parse_options(options: &[&str]) -> Result<Options, String> {
    let mut parsed = Options {
        runs: DEFAULT_RUNS,
        only_batch: false,
        only_c: false,
        only_work_precision: false,
    };
    let mut rest = options;
    loop {
        rest = match rest {
            [] => return Ok(parsed),
            ["--runs", n, tail @ ..] => {
                parsed.runs = n
                    .parse::<usize>()
                    .ok()
                    .filter(|&n| n > 0)
                    .ok_or(format!("--runs takes a positive number, not `{n}`"))?;
                tail
            }
            ["--only", "batch", tail @ ..] => {
                parsed.only_batch = true;
                tail
            }
            ["--only", "c", tail @ ..] => {
                parsed.only_c = true;
                tail
            }
            ["--only", "work-precision", tail @ ..] => {
                parsed.only_work_precision = true;
                tail
            }
            ["--only", part, ..] => {
                return Err(format!(
                    "--only takes `batch` (the batch runner's part), `c` (the comparison with \
                     the same algorithm in C) or `work-precision` (the work-precision diagram), \
                     not `{part}`"
                ));
            }
            _ => {
                return Err(format!(
                    "unknown options `{}` for bench; expected `--runs N` and `--only batch|c|work-precision`",
                    options.join(" ")
                ));
            }
        }
    }
}

/// `cargo xtask bench [--runs N] [--only batch|c|work-precision]`.
pub fn run(workspace: &Workspace, options: Options) -> Result<(), String> {
    let path = workspace.root().join("BENCHMARKS.md");
    if options.only_c {
        let archive = packaged_or_variable(workspace, &fmus::CAR);
        println!("the comparison with C alone, on {}", archive.display());
        if let Some(comparison) = c_peer::compare(workspace, &archive, options.runs)? {
            c_peer::write_section(&path, &comparison.markdown(&machine()))?;
            println!(
                "section \"{}\" written to {}",
                &c_peer::SECTION[3..],
                path.display()
            );
        }
        return Ok(());
    }
    if options.only_work_precision {
        let archive = packaged_or_variable(workspace, &fmus::CAR);
        println!("the work-precision diagram alone, on {}", archive.display());
        let python = python_env::prepare(workspace)?;
        let section = run_work_precision(workspace, &python, &archive, options.runs)?;
        let old = fs::read_to_string(&path).unwrap_or_default();
        let text = batch_bench::replace_section(&old, work_precision::SECTION, &section);
        fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
        println!(
            "section \"{}\" written to {}",
            &work_precision::SECTION[3..],
            path.display()
        );
        return Ok(());
    }
    if options.only_batch {
        let fmus = batch_bench::Fmus {
            car: packaged_or_variable(workspace, &fmus::CAR),
            driver: packaged_or_variable(workspace, &fmus::DRIVER),
        };
        println!(
            "the batch part alone, on {} and {}",
            fmus.car.display(),
            fmus.driver.display()
        );
        return run_batch(workspace, &python_env::prepare(workspace)?, &fmus, &path);
    }
    let runs = options.runs;
    let [car, driver] = package::package_fmu(workspace, package::Selection::All)?;
    let archive = car.fmi2;
    run_criterion(workspace)?;
    let criterion = CRITERION_TABLE
        .iter()
        .map(|&(id, _)| criterion_median(workspace, id).map(|ns| (id, ns)))
        .collect::<Result<Vec<_>, _>>()?;

    println!("\n==> the native FMU: {runs} runs of the {DURATION} s sine steer");
    let fmu = PackagedFmu::load(&archive, &workspace.unpacked_binaries())?;
    let native = median(
        (0..runs)
            .map(|_| drive(&fmu, DURATION, STEP, TOLERANCE))
            .collect::<Result<_, _>>()?,
    );

    let c_comparison = c_peer::compare(workspace, &archive, runs)?;

    println!("\n==> the peers: fmpy and NumPy + scipy, {runs} runs each");
    let python = python_env::prepare(workspace)?;
    let peers = run_peers(workspace, &python, &archive, runs)?;

    println!(
        "\n==> scaling: {SWEEP_DURATION} s sine steer over communication steps and tolerances"
    );
    let mut scaling = Vec::new();
    for step in SWEEP_STEPS {
        let seconds = median_of(runs.min(3), || drive(&fmu, SWEEP_DURATION, step, TOLERANCE))?;
        scaling.push(("step", step, TOLERANCE, seconds / SWEEP_DURATION));
    }
    for tolerance in SWEEP_TOLERANCES {
        let seconds = median_of(runs.min(3), || {
            drive(&fmu, SWEEP_DURATION, SWEEP_TOLERANCE_STEP, tolerance)
        })?;
        scaling.push((
            "tolerance",
            SWEEP_TOLERANCE_STEP,
            tolerance,
            seconds / SWEEP_DURATION,
        ));
    }
    let figure = plot_scaling(workspace, &python, &scaling)?;
    fmu.keep_loaded_until_exit();

    let work_precision_section = run_work_precision(workspace, &python, &archive, runs)?;

    let report = Report {
        runs,
        criterion,
        native,
        peers,
        scaling,
        figure_written: figure,
        // without the C code, the previous comparison stays
        c_figures: c_comparison.as_ref().map(|comparison| comparison.c_figures),
        c_section: match &c_comparison {
            Some(comparison) => Some(comparison.markdown(&machine())),
            None => fs::read_to_string(&path).ok().and_then(|old| {
                batch_bench::find_section(&old, c_peer::SECTION).map(str::to_string)
            }),
        },
    };
    let mut text = report.markdown(&machine());
    println!("\n{text}");
    if let Some(section) = &report.c_section {
        text = batch_bench::replace_section(&text, c_peer::SECTION, section);
    }
    text = batch_bench::replace_section(&text, work_precision::SECTION, &work_precision_section);
    // the previous batch section stays until the batch part replaces it
    if let Some(batch) = fs::read_to_string(&path)
        .ok()
        .as_deref()
        .and_then(|old| batch_bench::find_section(old, batch_bench::SECTION))
    {
        text = batch_bench::replace_section(&text, batch_bench::SECTION, batch);
    }
    fs::write(&path, &text).map_err(|e| format!("{}: {e}", path.display()))?;
    println!("written to {}", path.display());
    let fmus = batch_bench::Fmus {
        car: archive,
        driver: driver.fmi2,
    };
    run_batch(workspace, &python, &fmus, &path)
}

/// The work-precision part ([`work_precision`]): measured and drawn; its
/// section of `BENCHMARKS.md`.
fn run_work_precision(
    workspace: &Workspace,
    python: &Path,
    archive: &Path,
    runs: usize,
) -> Result<String, String> {
    println!("\n==> work and precision: the FMU and the C code at tolerances 1e-3 to 1e-10");
    let points = work_precision::measure(workspace, python, archive, runs)?;
    let figure = match &points {
        Some(points) => work_precision::plot(workspace, python, points)?,
        None => false,
    };
    Ok(work_precision::markdown(points.as_deref(), figure))
}

/// The batch part: measured, run, and written as its section of `path`.
fn run_batch(
    workspace: &Workspace,
    python: &Path,
    fmus: &batch_bench::Fmus,
    path: &Path,
) -> Result<(), String> {
    let section = batch_bench::run(workspace, python, fmus, &machine())?;
    println!("\n{section}");
    batch_bench::write_section(path, &section)?;
    println!(
        "section \"{}\" written to {}",
        &batch_bench::SECTION[3..],
        path.display()
    );
    Ok(())
}

/// The FMI 2.0 archive of `fmu` that its variable names
/// (`$SINGLETRACK_FMU`, `$SINGLETRACK_DRIVER_FMU`), else where `cargo xtask
/// fmu` writes it.
fn packaged_or_variable(workspace: &Workspace, fmu: &fmus::Fmu) -> std::path::PathBuf {
    std::env::var_os(fmu.fmi2_variable)
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| workspace.fmu_archive(fmu.model_identifier))
}

/// `cargo bench` of the FMU crate's criterion benchmarks, with measurement
/// times that keep the whole run within a few minutes.
fn run_criterion(workspace: &Workspace) -> Result<(), String> {
    println!("\n==> criterion benchmarks");
    let mut cargo = workspace.cargo();
    cargo.args([
        "bench",
        "--package",
        crate::workspace::FMU_PACKAGE,
        "--bench",
        "right_hand_side",
        "--bench",
        "fmi2_step",
        "--bench",
        "fmi2_model_exchange",
        "--",
        "--warm-up-time",
        "1",
        "--measurement-time",
        "3",
    ]);
    process::run(&mut cargo)
}

/// The median [ns] criterion measured for benchmark `id`, from its
/// `new/estimates.json`.
fn criterion_median(workspace: &Workspace, id: &str) -> Result<f64, String> {
    let path = workspace
        .criterion_dir()
        .join(id)
        .join("new")
        .join("estimates.json");
    let text = fs::read_to_string(&path).map_err(|e| {
        format!(
            "{}: {e}; criterion writes it for the benchmark {id}",
            path.display()
        )
    })?;
    number_after(&text, "\"median\":")
        .and_then(|rest| number_after(rest, "\"point_estimate\":"))
        .and_then(leading_number)
        .ok_or_else(|| format!("{} has no median point estimate", path.display()))
}

/// The text after the first `key` in `text`.
fn number_after<'a>(text: &'a str, key: &str) -> Option<&'a str> {
    text.find(key).map(|at| &text[at + key.len()..])
}

/// The number `text` starts with.
fn leading_number(text: &str) -> Option<f64> {
    let text = text.trim_start();
    let end = text
        .find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E')))
        .unwrap_or(text.len());
    text[..end].parse().ok()
}

/// Drives the sine steer for `duration` seconds in steps of `step` at
/// `tolerance`: instantiate, initialise, then before every `fmi2DoStep` the
/// steering angle, after it every output. Returns the wall time [s] from
/// instantiation to free.
fn drive(fmu: &PackagedFmu, duration: f64, step: f64, tolerance: f64) -> Result<f64, String> {
    let outputs: Vec<fmi2ValueReference> = fmu
        .description
        .variables
        .iter()
        .filter(|v| v.causality == "output")
        .map(|v| v.value_reference)
        .collect();
    let mut values = vec![0.0; outputs.len()];
    let (v, gear, phi, delta) = (
        fmu.value_reference("v")?,
        fmu.value_reference("gear")?,
        fmu.value_reference("phi")?,
        fmu.value_reference("delta")?,
    );
    let steps = (duration / step).round() as u64;
    // SAFETY: each function is declared with its signature in the FMI 2.0
    // headers, `fmu` outlives every call, and every array holds the number of
    // elements passed with it.
    unsafe {
        let setup: SetupExperiment = fmu.function("fmi2SetupExperiment")?;
        let enter: Lifecycle = fmu.function("fmi2EnterInitializationMode")?;
        let exit: Lifecycle = fmu.function("fmi2ExitInitializationMode")?;
        let set_real: SetReal = fmu.function("fmi2SetReal")?;
        let set_integer: SetInteger = fmu.function("fmi2SetInteger")?;
        let get_real: GetReal = fmu.function("fmi2GetReal")?;
        let do_step: DoStep = fmu.function("fmi2DoStep")?;
        let free: FreeInstance = fmu.function("fmi2FreeInstance")?;

        let start = Instant::now();
        let c = fmu.instantiate_silently(c"bench")?;
        let mut run = || -> Result<(), String> {
            check(
                setup(c, fmi2True, tolerance, 0.0, fmi2False, 0.0),
                "fmi2SetupExperiment",
            )?;
            check(enter(c), "fmi2EnterInitializationMode")?;
            check(set_real(c, &v, 1, &SPEED), "fmi2SetReal(v)")?;
            check(set_integer(c, &gear, 1, &GEAR), "fmi2SetInteger(gear)")?;
            check(set_real(c, &phi, 1, &PEDAL), "fmi2SetReal(phi)")?;
            check(exit(c), "fmi2ExitInitializationMode")?;
            for k in 0..steps {
                let t = k as f64 * step;
                let angle = steering(t);
                check(set_real(c, &delta, 1, &angle), "fmi2SetReal(delta)")?;
                check(do_step(c, t, step, fmi2True), "fmi2DoStep")?;
                check(
                    get_real(c, outputs.as_ptr(), outputs.len(), values.as_mut_ptr()),
                    "fmi2GetReal",
                )?;
            }
            Ok(())
        };
        let result = run();
        free(c);
        result.map(|()| start.elapsed().as_secs_f64())
    }
}

/// The steering angle of the sine steer at time `t`.
fn steering(t: f64) -> f64 {
    AMPLITUDE * (2.0 * std::f64::consts::PI * FREQUENCY * t).sin()
}

fn median_of(runs: usize, mut run: impl FnMut() -> Result<f64, String>) -> Result<f64, String> {
    Ok(median(
        (0..runs.max(1)).map(|_| run()).collect::<Result<_, _>>()?,
    ))
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// One peer's runs, as `benches/python/peers.py` reports them.
struct Peer {
    name: String,
    seconds: f64,
}

/// Runs `benches/python/peers.py` and reads the median of each peer.
fn run_peers(
    workspace: &Workspace,
    python: &Path,
    archive: &Path,
    runs: usize,
) -> Result<Vec<Peer>, String> {
    let script = workspace
        .root()
        .join("benches")
        .join("python")
        .join("peers.py");
    let mut command = Command::new(python);
    command
        .arg(&script)
        .arg(archive)
        .arg(runs.to_string())
        .arg(DURATION.to_string());
    println!("$ {}", process::command_line(&command));
    let output = process::capture(&mut command)?;
    if !output.status.success() {
        return Err(format!(
            "`{}` {}:\n{}",
            process::command_line(&command),
            process::describe_status(output.status),
            String::from_utf8_lossy(&output.stderr)
        ));
    }
    let stdout = String::from_utf8_lossy(&output.stdout);
    let mut peers = Vec::new();
    for line in stdout.lines().filter(|line| line.starts_with('{')) {
        let name = number_after(line, "\"peer\": \"")
            .and_then(|rest| rest.split('"').next())
            .ok_or_else(|| format!("no peer name in {line}"))?;
        let list = number_after(line, "\"seconds\": [")
            .and_then(|rest| rest.split(']').next())
            .ok_or_else(|| format!("no run times in {line}"))?;
        let seconds = list
            .split(',')
            .map(|s| s.trim().parse::<f64>())
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| format!("a run time in {line}: {e}"))?;
        peers.push(Peer {
            name: name.to_string(),
            seconds: median(seconds),
        });
    }
    if peers.len() != 2 {
        return Err(format!(
            "{} reported {} peers, expected fmpy and numpy:\n{stdout}",
            script.display(),
            peers.len()
        ));
    }
    Ok(peers)
}

/// Writes the sweeps to a CSV file and plots them with matplotlib into
/// `benches/scaling.png`; false (with a warning) if the plot failed.
fn plot_scaling(
    workspace: &Workspace,
    python: &Path,
    scaling: &[(&str, f64, f64, f64)],
) -> Result<bool, String> {
    let folder = workspace.bench_dir();
    fs::create_dir_all(&folder).map_err(|e| format!("{}: {e}", folder.display()))?;
    let csv = folder.join("scaling.csv");
    let mut text = String::from("sweep,step_s,tolerance,cost\n");
    for (sweep, step, tolerance, cost) in scaling {
        let _ = writeln!(text, "{sweep},{step:e},{tolerance:e},{cost:e}");
    }
    fs::write(&csv, text).map_err(|e| format!("{}: {e}", csv.display()))?;
    let script = workspace
        .root()
        .join("benches")
        .join("python")
        .join("plot_scaling.py");
    let figure = workspace.root().join("benches").join("scaling.png");
    let mut command = Command::new(python);
    command.arg(script).arg(&csv).arg(&figure);
    match process::run(&mut command) {
        Ok(()) => Ok(true),
        Err(error) => {
            eprintln!("warning: the scaling figure was not drawn: {error}");
            Ok(false)
        }
    }
}

/// The machine the numbers were measured on.
fn machine() -> String {
    let cpu = fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|info| {
            info.lines()
                .find(|line| line.starts_with("model name"))
                .and_then(|line| line.split(':').nth(1))
                .map(|name| name.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let first_line = |program: &str, argument: &str| {
        process::capture(Command::new(program).arg(argument))
            .ok()
            .map(|output| String::from_utf8_lossy(&output.stdout).trim().to_string())
            .and_then(|text| text.lines().next().map(str::to_string))
            .unwrap_or_else(|| format!("{program}: unknown"))
    };
    format!(
        "{cpu}, {cores} cores available; {}; {}",
        first_line("uname", "-sr"),
        first_line("rustc", "-V")
    )
}

/// Everything one run measured.
struct Report {
    runs: usize,
    /// Criterion's median [ns] per benchmark id.
    criterion: Vec<(&'static str, f64)>,
    /// The native FMU's median wall time of the maneuver [s].
    native: f64,
    peers: Vec<Peer>,
    /// (sweep, communication step, tolerance, seconds per simulated second).
    scaling: Vec<(&'static str, f64, f64, f64)>,
    figure_written: bool,
    /// The section "Against the same algorithm in C", if there is one.
    c_section: Option<String>,
    /// The C bench's figures of this run, if the C code was measured.
    c_figures: Option<c_peer::CFigures>,
}

/// A duration [s] in the unit that reads best.
fn duration(seconds: f64) -> String {
    if seconds >= 1.0 {
        format!("{seconds:.2} s")
    } else if seconds >= 1e-3 {
        format!("{:.1} ms", seconds * 1e3)
    } else if seconds >= 1e-6 {
        format!("{:.2} µs", seconds * 1e6)
    } else {
        format!("{:.1} ns", seconds * 1e9)
    }
}

impl Report {
    fn criterion_ns(&self, id: &str) -> f64 {
        self.criterion
            .iter()
            .find(|(name, _)| *name == id)
            .map_or(f64::NAN, |(_, ns)| *ns)
    }

    fn markdown(&self, machine: &str) -> String {
        let steps = (DURATION / STEP).round();
        let mut md = String::new();
        let _ = writeln!(md, "# Benchmarks\n");
        let _ = writeln!(
            md,
            "Written by `cargo xtask bench` (median of {} runs each; criterion's median for \
             its benchmarks) on: {machine}.\n",
            self.runs
        );
        let _ = writeln!(
            md,
            "## The FMU and what a user would use instead\n\n\
             The maneuver: a {DURATION} s sine steer ({AMPLITUDE} rad, {FREQUENCY} Hz) from \
             {SPEED} m/s in gear {GEAR} with the pedal at {PEDAL}, Pacejka tyres, relative \
             tolerance {TOLERANCE:e} (absolute: that times each state's nominal), outputs on a \
             {} ms grid ({steps} communication steps).\n",
            STEP * 1e3
        );
        let _ = writeln!(
            md,
            "| peer | per simulated second | per communication step | real-time factor | ratio to native FMU |\n\
             |---|---:|---:|---:|---:|"
        );
        let mut rows = vec![(
            "SingleTrack.fmu driven natively from Rust (the packaged binary, every output read at each step)"
                .to_string(),
            self.native,
        )];
        for peer in &self.peers {
            let label = match peer.name.as_str() {
                "fmpy" => "SingleTrack.fmu driven by fmpy's `simulate_fmu`".to_string(),
                "numpy" => {
                    "the same model in NumPy, scipy `solve_ivp` (RK45, one call, `t_eval` on the grid)"
                        .to_string()
                }
                other => other.to_string(),
            };
            rows.push((label, peer.seconds));
        }
        for (label, seconds) in &rows {
            let _ = writeln!(
                md,
                "| {label} | {} | {} | {:.0}× | {:.1} |",
                duration(seconds / DURATION),
                duration(seconds / steps),
                DURATION / seconds,
                seconds / self.native
            );
        }
        let _ = writeln!(
            md,
            "\nfmpy's row minus the native row is the importer's share. solve_ivp takes steps \
             across the 1 ms input samples (it is not restarted at each), as a NumPy user would \
             run it; its output on the grid is its dense output.\n"
        );

        let _ = writeln!(md, "## criterion (`cargo bench`)\n");
        let _ = writeln!(md, "| benchmark | median |\n|---|---:|");
        for &(id, label) in &CRITERION_TABLE {
            let _ = writeln!(
                md,
                "| {label} (`{id}`) | {} |",
                duration(self.criterion_ns(id) * 1e-9)
            );
        }
        let _ = writeln!(
            md,
            "\n\"Per stage\" is what the integrator pays at each of its stages: the share of \
             the inputs (the pedal's exponential, the steering angle's sine and cosine, brake \
             and wind forces) is computed once per communication step. \"From the inputs\" is \
             one evaluation from scratch.\n"
        );

        let _ = writeln!(md, "## Targets\n");
        let c = self.c_figures;
        if c.is_some() {
            let _ = writeln!(
                md,
                "| target | measured | holds | the C code in this run |\n|---|---:|:---:|---:|"
            );
        } else {
            let _ = writeln!(md, "| target | measured | holds |\n|---|---:|:---:|");
        }
        let targets = [
            (
                "Pacejka right-hand side ≤ 100 ns",
                self.criterion_ns(RHS_PACEJKA) * 1e-9,
                100e-9,
                c.map(|c| c.rhs_pacejka),
            ),
            (
                "AT right-hand side ≤ 60 ns",
                self.criterion_ns(RHS_AT) * 1e-9,
                60e-9,
                c.map(|c| c.rhs_at),
            ),
            (
                "1 ms fmi2DoStep + fmi2GetReal of all outputs, cruising ≤ 0.5 µs",
                self.criterion_ns(CRUISING_1MS) * 1e-9,
                0.5e-6,
                c.map(|c| c.step_cruise),
            ),
            (
                "60 s sine steer at 1 ms natively ≤ 50 ms",
                self.native,
                50e-3,
                c.map(|c| c.maneuver),
            ),
        ];
        for (target, measured, limit, c) in targets {
            let holds = if measured <= limit { "yes" } else { "no" };
            let c = c.map(|c| format!(" {} |", duration(c))).unwrap_or_default();
            let _ = writeln!(md, "| {target} | {} | {holds} |{c}", duration(measured));
        }
        if c.is_some() {
            let _ = writeln!(
                md,
                "\nThe last column is the C code's own bench in this run, for the scale of the \
                 machine: its right-hand side is one evaluation from the inputs (compare the \
                 FMU's \"from the inputs\" rows above), its cruising step is the step alone, \
                 without FMI calls or outputs, and its sine steer is that of the section \
                 below (gear 4, pedal 0.0885), not the one of the table at the top."
            );
        }
        if self.c_section.is_some() {
            let _ = writeln!(
                md,
                "\nThe FMU against the same model and integrator in plain C, per step, cruising \
                 and on the 60 s sine steer: [Against the same algorithm in C](#against-the-same-algorithm-in-c)."
            );
        }

        let _ = writeln!(md, "\n## Scaling\n");
        if self.figure_written {
            let _ = writeln!(md, "![cost per simulated second](benches/scaling.png)\n");
        }
        let _ = writeln!(
            md,
            "The native FMU on a {SWEEP_DURATION} s sine steer: cost per simulated second.\n"
        );
        let _ = writeln!(
            md,
            "| communication step | tolerance | per simulated second | real-time factor |\n\
             |---:|---:|---:|---:|"
        );
        for (_, step, tolerance, cost) in &self.scaling {
            let _ = writeln!(
                md,
                "| {} ms | {tolerance:e} | {} | {:.0}× |",
                step * 1e3,
                duration(*cost),
                1.0 / cost
            );
        }
        md
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_of_criterions_estimates_is_found() {
        let json = r#"{"mean":{"confidence_interval":{"lower_bound":1.0},"point_estimate":82.2},"median":{"confidence_interval":{"confidence_level":0.95,"lower_bound":75.1,"upper_bound":76.8},"point_estimate":75.90871137954387,"standard_error":0.48}}"#;
        let value = number_after(json, "\"median\":")
            .and_then(|rest| number_after(rest, "\"point_estimate\":"))
            .and_then(leading_number);
        assert_eq!(value, Some(75.90871137954387));
    }

    #[test]
    fn the_options_are_read_in_any_order() {
        assert_eq!(
            parse_options(&[]),
            Ok(Options {
                runs: DEFAULT_RUNS,
                only_batch: false,
                only_c: false,
                only_work_precision: false
            })
        );
        assert_eq!(
            parse_options(&["--only", "batch", "--runs", "3"]),
            Ok(Options {
                runs: 3,
                only_batch: true,
                only_c: false,
                only_work_precision: false
            })
        );
        assert_eq!(
            parse_options(&["--only", "work-precision"]).map(|o| o.only_work_precision),
            Ok(true)
        );
        assert_eq!(
            parse_options(&["--runs", "2", "--only", "c"]),
            Ok(Options {
                runs: 2,
                only_batch: false,
                only_c: true,
                only_work_precision: false
            })
        );
        assert!(
            parse_options(&["--only", "criterion"])
                .unwrap_err()
                .contains("`batch` (the batch runner's part), `c`")
        );
        assert!(parse_options(&["--runs", "0"]).is_err());
    }

    #[test]
    fn the_median_of_an_even_count_is_the_mean_of_the_middle_two() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 3.0, 2.0]), 2.5);
    }
}
