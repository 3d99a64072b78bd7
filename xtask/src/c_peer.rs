//! The same model and integrator written plainly in C, as a peer of the FMU:
//! the folder `../shared/perf-limit` beside the workspace (read-only, never
//! copied into the repository), compiled with gcc into `target/perf-limit/`.
//!
//! Both are optional: without the folder or without gcc the bench says what
//! is missing and measures the rest.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::batch_bench;
use crate::fmi2_types::*;
use crate::packaged_fmu::*;
use crate::process;
use crate::system_packages;
use crate::workspace::Workspace;

/// The C reference's folder, relative to the workspace root.
pub const PERF_LIMIT: &str = "../shared/perf-limit";

/// The C reference's model and integrator, linked into every program built against it.
const MODEL_SOURCE: &str = "single_track.c";

/// The variable that names the C reference's folder instead, for a clone
/// of the workspace that does not sit beside it.
pub const PERF_LIMIT_VARIABLE: &str = "SINGLETRACK_PERF_LIMIT";

/// The folder of the C reference (`<workspace>/../shared/perf-limit`), if it exists.
/// `$SINGLETRACK_PERF_LIMIT`, when set, names it instead.
pub fn perf_limit_dir(workspace: &Workspace) -> Option<PathBuf> {
    let folder = std::env::var_os(PERF_LIMIT_VARIABLE)
        .filter(|value| !value.is_empty())
        .map_or_else(|| workspace.root().join(PERF_LIMIT), PathBuf::from);
    folder
        .join(MODEL_SOURCE)
        .is_file()
        .then(|| folder.canonicalize().unwrap_or(folder))
}

/// Where the programs built against the C reference go: `target/perf-limit/`.
pub fn output_dir(workspace: &Workspace) -> PathBuf {
    workspace.target_dir().join("perf-limit")
}

/// Why the C peer cannot be built here, if it cannot: the folder or gcc is
/// missing. A line for the bench's output ("not measured: …").
pub fn unavailable(workspace: &Workspace) -> Option<String> {
    if perf_limit_dir(workspace).is_none() {
        return Some(format!(
            "not measured: {PERF_LIMIT} not found (expected {}/{MODEL_SOURCE} beside the \
             workspace, with the C model and integrator, or ${PERF_LIMIT_VARIABLE} naming \
             that folder)",
            workspace.root().join(PERF_LIMIT).display()
        ));
    }
    if system_packages::find_on_path("gcc").is_none() {
        return Some(
            "not measured: gcc not found on PATH (the C peer is compiled with \
             `gcc -std=c99 -O2`; install gcc, e.g. `apt-get install gcc`)"
                .to_string(),
        );
    }
    None
}

/// Compiles `gcc -std=c99 -O2 <perf-limit>/single_track.c <sources...> -lm -o target/perf-limit/<name>`
/// (plus `-ldl` if needed); Ok(None) when the C reference or gcc is absent (the bench says so and goes on).
///
/// The reference's folder is on the include path (`#include "single_track.h"`),
/// and `-g` keeps the symbols for callgrind without changing the code.
/// `-std=c99` keeps floating-point contraction off, so the results do not
/// depend on the optimisation level.
pub fn compile(
    workspace: &Workspace,
    name: &str,
    sources: &[PathBuf],
) -> Result<Option<PathBuf>, String> {
    if let Some(reason) = unavailable(workspace) {
        println!("{reason}");
        return Ok(None);
    }
    let Some(folder) = perf_limit_dir(workspace) else {
        return Ok(None);
    };
    let out_dir = output_dir(workspace);
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let program = out_dir.join(name);
    let mut gcc = compile_command(&folder, sources, &program);
    process::run(&mut gcc).map_err(|error| {
        format!(
            "{error}: the C peer {name} did not compile (gcc -std=c99 -O2 against {PERF_LIMIT})"
        )
    })?;
    Ok(Some(program))
}

/// The gcc command line of [`compile`].
fn compile_command(folder: &Path, sources: &[PathBuf], program: &Path) -> Command {
    let mut gcc = Command::new("gcc");
    gcc.args(["-std=c99", "-O2", "-g"])
        .arg("-I")
        .arg(folder)
        .arg(folder.join(MODEL_SOURCE))
        .args(sources)
        .args(["-lm", "-ldl", "-o"])
        .arg(program);
    gcc
}

/// The heading of the section of `BENCHMARKS.md` this part writes.
pub const SECTION: &str = "## Against the same algorithm in C";

/// The C reference's maneuvers (its `bench.c`, and the drivers of
/// `benches/peer/`): the tolerance, cruising, and the sine steer.
const TOLERANCE: f64 = 1e-6;
const C_ABSOLUTE_TOLERANCE: f64 = 1e-8;
const GEAR: i32 = 4;
const CRUISE_SPEED: f64 = 30.0;
const CRUISE_PEDAL: f64 = 0.3;
/// bench.c's cruising figure: per repetition an instance started afresh,
/// warmed up, then timed; the median over the runs of the mean per step.
const CRUISE_WARM_UP: usize = 100;
const CRUISE_TIMED: usize = 1000;
const CRUISE_REPETITIONS: usize = 20;
const C_BENCH_RUNS: usize = 7;
const SINE_SPEED: f64 = 20.0;
const SINE_PEDAL: f64 = 0.0885;
const SINE_AMPLITUDE: f64 = 0.03;
const SINE_FREQUENCY: f64 = 0.5;
const SINE_STEPS: usize = 60_000;
/// The cruise under callgrind: as long as the sine steer.
const COUNTED_CRUISE_STEPS: usize = 60_000;

/// How far apart (relative, per state) the FMU's and the C code's end states
/// may be before the bench warns: a hundred times the tolerance, for two
/// implementations of one algorithm whose absolute tolerances differ.
const AGREEMENT: f64 = 1e-4;

/// The functions listed per side in the section.
const TOP_FUNCTIONS: usize = 12;

/// The six states, in the C reference's order.
const STATES: [&str; 6] = ["x", "y", "v", "beta", "psi", "w_z"];

/// The programs of `benches/peer/`: drivers of the packaged FMU and of the
/// C reference's API on the same maneuvers, for callgrind and the checks.
const FMU_DRIVER: &str = "fmu_drive";
const C_DRIVER: &str = "c_drive";

/// What the comparison with the C reference measured.
pub struct Comparison {
    /// Rounds of the C bench and the FMU taken in turns, of which the median counts.
    pub rounds: usize,
    /// The number of Real outputs the FMU reads after each step.
    pub outputs: usize,
    /// Per maneuver, the wall times per communication step.
    pub wall: Vec<WallTime>,
    /// The 1-minute load average before the rounds and after them, where
    /// `/proc/loadavg` tells (the wall times depend on it).
    pub load_average: Option<(f64, f64)>,
    /// Per maneuver, how the end states and the step counts compare.
    pub agreement: Vec<Agreement>,
    /// Instructions per communication step under callgrind, or why they were
    /// not counted.
    pub instructions: Result<Vec<Instructions>, String>,
    /// The C bench's figures that the targets of BENCHMARKS.md have a match
    /// for, medians over the rounds.
    pub c_figures: CFigures,
    /// The command lines run, relative to the workspace root.
    pub commands: Vec<String>,
    /// The costliest functions per communication step of the sine steer (by
    /// their own instructions, callgrind_annotate's exclusive cost), for the
    /// FMU and for the C code, where the profiles could be annotated.
    pub top_functions: Vec<(&'static str, Vec<(String, f64)>)>,
}

/// The C bench's own figures [s] beside which the FMU's targets read: what
/// the same algorithm takes on the machine of the run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CFigures {
    /// One right-hand side from the inputs, Pacejka tyres.
    pub rhs_pacejka: f64,
    /// One right-hand side from the inputs, AT tyres.
    pub rhs_at: f64,
    /// One 1 ms step, cruising.
    pub step_cruise: f64,
    /// The 60 s sine steer.
    pub maneuver: f64,
}

/// One maneuver's wall time per communication step [s], the median over the
/// rounds of each side, and the median of the rounds' ratios (a round's two
/// measurements are a few seconds apart, so its ratio is the less disturbed
/// by the machine's load changing).
pub struct WallTime {
    pub maneuver: &'static str,
    pub c: f64,
    pub fmu: f64,
    pub ratio: f64,
}

impl WallTime {
    fn of(maneuver: &'static str, c: Vec<f64>, fmu: Vec<f64>) -> Self {
        let ratios = c.iter().zip(&fmu).map(|(c, f)| f / c).collect();
        WallTime {
            maneuver,
            c: median(c),
            fmu: median(fmu),
            ratio: median(ratios),
        }
    }
}

/// One maneuver's end states and solver counters, FMU against C.
pub struct Agreement {
    pub maneuver: &'static str,
    /// The largest |FMU − C| / max(|FMU|, |C|) over the six states.
    pub largest_relative_difference: f64,
    /// Accepted steps and right-hand-side evaluations: C, FMU.
    pub c_steps: (u64, u64),
    pub fmu_steps: (u64, u64),
}

/// One maneuver's instructions per communication step under callgrind.
pub struct Instructions {
    pub maneuver: &'static str,
    pub c: f64,
    pub fmu: f64,
}

/// Measures the FMU of `archive` against the C reference, or Ok(None) with
/// the reason printed when the C reference or gcc is missing.
pub fn compare(
    workspace: &Workspace,
    archive: &Path,
    rounds: usize,
) -> Result<Option<Comparison>, String> {
    println!("\n==> against the same algorithm in C");
    let Some(folder) = perf_limit_dir(workspace) else {
        println!("{}", unavailable(workspace).unwrap_or_default());
        return Ok(None);
    };
    println!("the C code of {}", folder.display());
    let Some(bench) = compile(workspace, "bench", &[folder.join("bench.c")])? else {
        return Ok(None);
    };
    let peer_sources = workspace.root().join("benches").join("peer");
    let c_driver = compile(
        workspace,
        C_DRIVER,
        &[peer_sources.join(format!("{C_DRIVER}.c"))],
    )?
    .ok_or("the C driver was not compiled")?;
    let fmu_driver = compile(
        workspace,
        FMU_DRIVER,
        &[peer_sources.join(format!("{FMU_DRIVER}.c"))],
    )?
    .ok_or("the FMU driver was not compiled")?;

    let fmu = PackagedFmu::load(archive, &workspace.unpacked_binaries())?;
    let binary = workspace
        .unpacked_binaries()
        .join(format!("{}.so", fmu.model_identifier));
    let references = References::of(&fmu)?;
    let mut commands = vec![
        format!(
            "gcc -std=c99 -O2 -g -I {PERF_LIMIT} {PERF_LIMIT}/single_track.c \
             {PERF_LIMIT}/bench.c -lm -ldl -o target/perf-limit/bench \
             (and likewise benches/peer/{C_DRIVER}.c, benches/peer/{FMU_DRIVER}.c)"
        ),
        format!(
            "target/perf-limit/bench, then target/perf-limit/{FMU_DRIVER} \
             target/fmu/unpacked/{}.so GUID time 0 (value references), in turns",
            fmu.model_identifier
        ),
    ];

    let drivers = Drivers {
        c: &c_driver,
        fmu: &fmu_driver,
        binary: &binary,
        guid: fmu.description.guid.clone(),
        references: &references,
    };
    println!("{rounds} rounds: the C bench, then the FMU on the same maneuvers");
    let load_before = load_average();
    let (mut c_cruise, mut c_sine, mut fmu_cruise, mut fmu_sine) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut c_sine_state, mut fmu_sine_state) = (Vec::new(), Vec::new());
    let (mut c_rhs_pacejka, mut c_rhs_at) = (Vec::new(), Vec::new());
    for round in 0..rounds {
        let c = KeyValues::parse(&process::capture_stdout(&mut Command::new(&bench))?);
        c_cruise.push(c.value("step_cruise_ns")? * 1e-9);
        c_sine.push(c.value("maneuver_s")? / SINE_STEPS as f64);
        c_sine_state = c.values("final_state")?.to_vec();
        c_rhs_pacejka.push(c.value("rhs_pacejka_ns")? * 1e-9);
        c_rhs_at.push(c.value("rhs_at_ns")? * 1e-9);
        let f = KeyValues::parse(&process::capture_stdout(
            &mut drivers.fmu_command("time", 0, false),
        )?);
        fmu_cruise.push(f.value("step_cruise_ns")? * 1e-9);
        fmu_sine.push(f.value("maneuver_s")? / SINE_STEPS as f64);
        fmu_sine_state = f.values("final_state")?.to_vec();
        println!(
            "round {}: cruising C {} FMU {}; sine steer C {} FMU {}",
            round + 1,
            per_step(c_cruise[round]),
            per_step(fmu_cruise[round]),
            per_step(c_sine[round]),
            per_step(fmu_sine[round])
        );
    }
    let load_average = load_before.zip(self::load_average());
    let c_figures = CFigures {
        rhs_pacejka: median(c_rhs_pacejka),
        rhs_at: median(c_rhs_at),
        step_cruise: median(c_cruise.clone()),
        maneuver: median(c_sine.clone()) * SINE_STEPS as f64,
    };
    let wall = vec![
        WallTime::of("cruising", c_cruise, fmu_cruise),
        WallTime::of("60 s sine steer", c_sine, fmu_sine),
    ];

    let mut agreement = Vec::new();
    for (maneuver, mode, steps) in [
        ("cruising", "cruise", COUNTED_CRUISE_STEPS),
        ("60 s sine steer", "sine", SINE_STEPS),
    ] {
        let c = KeyValues::parse(&process::capture_stdout(
            &mut drivers.c_command(mode, steps),
        )?);
        let f = KeyValues::parse(&process::capture_stdout(
            &mut drivers.fmu_command(mode, steps, true),
        )?);
        let c_state = c.values("final_state")?;
        let f_state = f.values("final_state")?;
        if mode == "sine" {
            // the timed sine steers are the same runs as the drivers'
            for (who, timed, driven) in [
                ("C", &c_sine_state, c_state),
                ("FMU", &fmu_sine_state, f_state),
            ] {
                if timed.as_slice() != driven {
                    return Err(format!(
                        "the timed sine steer of the {who} ends at {timed:?}, its driver at \
                         {driven:?}: the two should be the same run"
                    ));
                }
            }
        }
        let difference = largest_relative_difference(f_state, c_state);
        if difference.is_nan() || difference > AGREEMENT {
            println!(
                "warning: on the {maneuver} the FMU ends at {f_state:?}, the C code at {c_state:?}: \
                 {difference:.1e} apart, more than the {AGREEMENT:e} that the same algorithm at \
                 tolerance {TOLERANCE:e} should keep; the two do not do the same work"
            );
        }
        agreement.push(Agreement {
            maneuver,
            largest_relative_difference: difference,
            c_steps: (c.count("accepted")?, c.count("rhs")?),
            fmu_steps: (f.count("accepted")?, f.count("evaluations")?),
        });
    }
    commands.push(format!(
        "target/perf-limit/{C_DRIVER} sine|cruise 60000; target/perf-limit/{FMU_DRIVER} \
         target/fmu/unpacked/{}.so GUID sine|cruise 60000 (value references) stats",
        fmu.model_identifier
    ));

    let instructions = count_instructions(workspace, &bench, &drivers, &mut commands);
    if let Err(reason) = &instructions {
        println!("{reason}");
    }
    let out_dir = output_dir(workspace);
    let top_functions = [("the FMU", "fmu-sine-symbols"), ("the C code", "c-sine")]
        .into_iter()
        .filter_map(|(side, name)| {
            let text = fs::read_to_string(out_dir.join(format!("callgrind.{name}.txt"))).ok()?;
            let top = costliest_functions(&text, TOP_FUNCTIONS)
                .into_iter()
                .map(|(function, total)| (function, total as f64 / SINE_STEPS as f64))
                .collect();
            Some((side, top))
        })
        .collect();
    let comparison = Comparison {
        rounds,
        outputs: references.outputs.len(),
        wall,
        load_average,
        agreement,
        instructions,
        c_figures,
        commands,
        top_functions,
    };
    println!("\n{}", comparison.table());
    Ok(Some(comparison))
}

/// The 1-minute load average, the first field of `/proc/loadavg`.
fn load_average() -> Option<f64> {
    fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// The value references the drivers of `benches/peer/` use, from the model
/// description.
pub struct References {
    delta: fmi2ValueReference,
    phi: fmi2ValueReference,
    v: fmi2ValueReference,
    gear: fmi2ValueReference,
    /// Every Real output, in the order of the model description.
    outputs: Vec<fmi2ValueReference>,
    /// x, y, v, beta, psi, w_z.
    states: [fmi2ValueReference; 6],
}

impl References {
    pub fn of(fmu: &PackagedFmu) -> Result<Self, String> {
        let outputs: Vec<_> = fmu
            .description
            .variables
            .iter()
            .filter(|v| v.causality == "output" && v.kind == "Real")
            .map(|v| v.value_reference)
            .collect();
        let mut states = [0; 6];
        for (slot, name) in states.iter_mut().zip(STATES) {
            *slot = fmu.value_reference(name)?;
        }
        Ok(References {
            delta: fmu.value_reference("delta")?,
            phi: fmu.value_reference("phi")?,
            v: fmu.value_reference("v")?,
            gear: fmu.value_reference("gear")?,
            outputs,
            states,
        })
    }

    /// The arguments every driver of the FMU takes after its own: the value
    /// references of delta, phi, v and gear, then the outputs and the
    /// states as comma-separated lists.
    pub fn driver_arguments(&self) -> Vec<String> {
        let list = |vrs: &[fmi2ValueReference]| {
            vrs.iter()
                .map(|vr| vr.to_string())
                .collect::<Vec<_>>()
                .join(",")
        };
        [self.delta, self.phi, self.v, self.gear]
            .map(|vr| vr.to_string())
            .into_iter()
            .chain([list(&self.outputs), list(&self.states)])
            .collect()
    }
}

/// The compiled drivers and what they need to drive the FMU's binary.
struct Drivers<'a> {
    c: &'a Path,
    fmu: &'a Path,
    binary: &'a Path,
    guid: String,
    references: &'a References,
}

impl<'a> Drivers<'a> {
    /// The same drivers on another build of the FMU's binary.
    fn with_binary(&self, binary: &'a Path) -> Drivers<'a> {
        Drivers {
            binary,
            guid: self.guid.clone(),
            ..*self
        }
    }

    fn c_command(&self, maneuver: &str, steps: usize) -> Command {
        let mut command = Command::new(self.c);
        command.arg(maneuver).arg(steps.to_string());
        command
    }

    fn fmu_command(&self, maneuver: &str, steps: usize, statistics: bool) -> Command {
        let mut command = Command::new(self.fmu);
        command
            .arg(self.binary)
            .arg(&self.guid)
            .arg(maneuver)
            .arg(steps.to_string())
            .args(self.references.driver_arguments());
        if statistics {
            command.arg("stats");
        }
        command
    }
}

/// A program's "key value value ..." lines, as the C bench and the drivers print them.
pub struct KeyValues(Vec<(String, Vec<f64>)>);

impl KeyValues {
    pub fn parse(text: &str) -> Self {
        KeyValues(
            text.lines()
                .filter_map(|line| {
                    let mut words = line.split_whitespace();
                    let key = words.next()?.to_string();
                    let values = words
                        .map(str::parse)
                        .collect::<Result<Vec<f64>, _>>()
                        .ok()?;
                    (!values.is_empty()).then_some((key, values))
                })
                .collect(),
        )
    }

    pub fn values(&self, key: &str) -> Result<&[f64], String> {
        self.0
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, values)| values.as_slice())
            .ok_or_else(|| format!("no line `{key} <number>` in the output"))
    }

    pub fn value(&self, key: &str) -> Result<f64, String> {
        match self.values(key)? {
            [value] => Ok(*value),
            values => Err(format!(
                "`{key}` has {} numbers, expected one",
                values.len()
            )),
        }
    }

    fn count(&self, key: &str) -> Result<u64, String> {
        let value = self.value(key)?;
        if value >= 0.0 && value.fract() == 0.0 {
            Ok(value as u64)
        } else {
            Err(format!("`{key}` is {value}, expected a count"))
        }
    }
}

/// The largest |a − b| / max(|a|, |b|) over the elements (0 where both are 0).
fn largest_relative_difference(a: &[f64], b: &[f64]) -> f64 {
    if a.len() != b.len() {
        return f64::NAN;
    }
    a.iter()
        .zip(b)
        .map(|(&a, &b)| {
            let scale = a.abs().max(b.abs());
            if scale == 0.0 {
                0.0
            } else {
                (a - b).abs() / scale
            }
        })
        .fold(0.0, f64::max)
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => values[n / 2],
        _ => 0.5 * (values[n / 2 - 1] + values[n / 2]),
    }
}

/// Runs each side under callgrind, counting only the function of its loop
/// (`--toggle-collect`), and divides by the steps; the annotated profiles go
/// to `target/perf-limit/callgrind.*.txt`. Err(reason) without valgrind.
fn count_instructions(
    workspace: &Workspace,
    bench: &Path,
    drivers: &Drivers,
    commands: &mut Vec<String>,
) -> Result<Vec<Instructions>, String> {
    let Some(valgrind) = system_packages::find_valgrind() else {
        return Err(
            "not counted: valgrind not found on PATH (`cargo xtask memcheck` installs it)".into(),
        );
    };
    println!("\n==> instructions per step (valgrind --tool=callgrind)");
    let out_dir = output_dir(workspace);
    let count = |name: &str, collect: &str, program: Command| -> Result<f64, String> {
        count_with(&valgrind, &out_dir, name, collect, program)
    };
    let c_cruise = count(
        "c-cruise",
        "drive_cruise",
        drivers.c_command("cruise", COUNTED_CRUISE_STEPS),
    )? / COUNTED_CRUISE_STEPS as f64;
    let mut maneuver = Command::new(bench);
    maneuver.arg("maneuver");
    let c_sine = count("c-sine", "run_maneuver", maneuver)? / SINE_STEPS as f64;
    let fmu_cruise = count(
        "fmu-cruise",
        "drive_cruise",
        drivers.fmu_command("cruise", COUNTED_CRUISE_STEPS, false),
    )? / COUNTED_CRUISE_STEPS as f64;
    let fmu_cruise_set = count(
        "fmu-cruise-set",
        "drive_cruise_set",
        drivers.fmu_command("cruise-set", COUNTED_CRUISE_STEPS, false),
    )? / COUNTED_CRUISE_STEPS as f64;
    let fmu_sine = count(
        "fmu-sine",
        "drive_sine",
        drivers.fmu_command("sine", SINE_STEPS, false),
    )? / SINE_STEPS as f64;
    // the packaged binary is stripped: the functions' names come from a build with symbols
    match symbolised_binary(workspace) {
        Ok(symbols) => {
            let named = drivers.with_binary(&symbols);
            for (name, collect, mode) in [
                ("fmu-sine-symbols", "drive_sine", "sine"),
                ("fmu-cruise-symbols", "drive_cruise", "cruise"),
            ] {
                count(name, collect, named.fmu_command(mode, SINE_STEPS, false))?;
            }
        }
        Err(error) => eprintln!("warning: no profile with the FMU's function names: {error}"),
    }
    commands.push(
        "valgrind --tool=callgrind --toggle-collect=run_maneuver target/perf-limit/bench maneuver; \
         valgrind --tool=callgrind --toggle-collect=drive_cruise target/perf-limit/c_drive cruise 60000; \
         valgrind --tool=callgrind --toggle-collect=drive_sine|drive_cruise|drive_cruise_set \
         target/perf-limit/fmu_drive … sine|cruise|cruise-set 60000 …; the profiles: \
         target/perf-limit/callgrind.*.out, annotated in callgrind.*.txt (the FMU's functions by \
         name in callgrind.fmu-*-symbols.txt, from the same build with its symbols)"
            .to_string(),
    );
    Ok(vec![
        Instructions {
            maneuver: "cruising",
            c: c_cruise,
            fmu: fmu_cruise,
        },
        Instructions {
            maneuver: "cruising, fmi2SetReal(phi) before each step",
            c: c_cruise,
            fmu: fmu_cruise_set,
        },
        Instructions {
            maneuver: "60 s sine steer",
            c: c_sine,
            fmu: fmu_sine,
        },
    ])
}

/// Runs `program` under callgrind, counting only in `collect`; its profile
/// goes to `out_dir/callgrind.<name>.out`, annotated into `.txt` beside it.
fn count_with(
    valgrind: &Path,
    out_dir: &Path,
    name: &str,
    collect: &str,
    program: Command,
) -> Result<f64, String> {
    let profile = out_dir.join(format!("callgrind.{name}.out"));
    let mut command = Command::new(valgrind);
    command
        .arg("--tool=callgrind")
        .arg(format!("--toggle-collect={collect}"))
        .arg(format!("--callgrind-out-file={}", profile.display()))
        .arg(program.get_program())
        .args(program.get_args());
    println!("$ {}", process::command_line(&command));
    let output = process::capture(&mut command)?;
    let stderr = String::from_utf8_lossy(&output.stderr);
    if !output.status.success() {
        return Err(format!(
            "`{}` {}:\n{stderr}",
            process::command_line(&command),
            process::describe_status(output.status)
        ));
    }
    let total = callgrind_collected(&stderr)
        .ok_or_else(|| format!("callgrind printed no `Collected :` line:\n{stderr}"))?;
    annotate(&profile, &out_dir.join(format!("callgrind.{name}.txt")));
    Ok(total as f64)
}

/// The FMU's binary built as the packaged one but with its symbol table (the
/// packaged one is stripped), into `target/perf-limit/symbols/`, so that
/// callgrind_annotate can name its functions (inlined code counts to the
/// function it is inlined into). The symbols do not change the generated
/// code; the counts of the packaged binary are the ones reported.
fn symbolised_binary(workspace: &Workspace) -> Result<PathBuf, String> {
    fmu_library(
        workspace,
        &output_dir(workspace).join("symbols"),
        ("CARGO_PROFILE_RELEASE_STRIP", "none"),
    )
}

/// The FMU's library built as the packaged one (`cargo rustc --release`,
/// a cdylib) into `target_dir`, with the environment variable `env` set for
/// the build: a variant of the packaged binary for a bench.
pub fn fmu_library(
    workspace: &Workspace,
    target_dir: &Path,
    (variable, value): (&str, &str),
) -> Result<PathBuf, String> {
    let mut cargo = workspace.cargo();
    cargo
        .args([
            "rustc",
            "--release",
            "--package",
            crate::workspace::FMU_PACKAGE,
            "--lib",
        ])
        .args(["--crate-type", "cdylib", "--target-dir"])
        .arg(target_dir)
        .env(variable, value);
    process::run(&mut cargo)?;
    let library = target_dir.join("release").join(format!(
        "lib{}.so",
        crate::workspace::FMU_PACKAGE.replace('-', "_")
    ));
    if library.is_file() {
        Ok(library)
    } else {
        Err(format!("{} was not built", library.display()))
    }
}

/// The total of callgrind's summary line `==PID== Collected : N`.
pub fn callgrind_collected(stderr: &str) -> Option<u64> {
    stderr.lines().find_map(|line| {
        let (_, rest) = line.split_once("Collected :")?;
        rest.trim().parse().ok()
    })
}

/// `callgrind_annotate` of `profile`, exclusive and inclusive, into `text`;
/// a warning if it cannot (the counts do not depend on it).
fn annotate(profile: &Path, text: &Path) {
    let mut report = String::new();
    for inclusive in ["no", "yes"] {
        let mut command = Command::new("callgrind_annotate");
        command
            .arg(format!("--inclusive={inclusive}"))
            .arg("--threshold=100")
            .arg(profile);
        match process::capture_stdout(&mut command) {
            Ok(out) => {
                let _ = writeln!(report, "### --inclusive={inclusive}\n\n{out}");
            }
            Err(error) => {
                eprintln!("warning: no annotated profile {}: {error}", text.display());
                return;
            }
        }
    }
    if let Err(error) = fs::write(text, report) {
        eprintln!("warning: {}: {error}", text.display());
    }
}

/// The `count` functions of callgrind_annotate's first (exclusive) table in
/// `text` with the most instructions, each function's lines summed (with
/// line tables a function is listed once per source file it has code from),
/// the costliest first.
pub fn costliest_functions(text: &str, count: usize) -> Vec<(String, u64)> {
    let mut totals: Vec<(String, u64)> = Vec::new();
    let table = text
        .split_once("file:function")
        .map_or("", |(_, rest)| rest)
        .lines()
        .skip_while(|line| line.starts_with('-') || line.trim().is_empty())
        .take_while(|line| !line.trim().is_empty() && !line.starts_with('-'));
    for line in table {
        let Some((number, rest)) = line.trim_start().split_once(' ') else {
            continue;
        };
        let Ok(instructions) = number.replace(',', "").parse::<u64>() else {
            continue;
        };
        let Some((_, location)) = rest.split_once("%)") else {
            continue;
        };
        let location = location.trim();
        let location = location
            .rsplit_once(" [")
            .map_or(location, |(name, _object)| name);
        let function = location
            .split_once(':')
            .map_or(location, |(_file, function)| function);
        match totals.iter_mut().find(|(name, _)| name == function) {
            Some((_, total)) => *total += instructions,
            None => totals.push((function.to_string(), instructions)),
        }
    }
    totals.sort_by_key(|&(_, total)| std::cmp::Reverse(total));
    totals.truncate(count);
    totals
}

/// A time per step in the unit that reads best.
fn per_step(seconds: f64) -> String {
    if seconds >= 1e-6 {
        format!("{:.3} µs", seconds * 1e6)
    } else {
        format!("{:.0} ns", seconds * 1e9)
    }
}

/// One row per maneuver of instruction counts: C, FMU and their ratio.
fn instruction_rows(md: &mut String, rows: &[Instructions]) {
    for row in rows {
        let _ = writeln!(
            md,
            "| {} | {:.0} | {:.0} | {:.3} |",
            row.maneuver,
            row.c,
            row.fmu,
            row.fmu / row.c
        );
    }
}

impl Comparison {
    /// The table printed at the end of the run: maneuver, C, FMU, ratio.
    pub fn table(&self) -> String {
        let mut md = String::new();
        let _ = writeln!(
            md,
            "| maneuver | C per step | FMU per step | FMU / C |\n|---|---:|---:|---:|"
        );
        for row in &self.wall {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {:.2} |",
                row.maneuver,
                per_step(row.c),
                per_step(row.fmu),
                row.ratio
            );
        }
        if let Ok(rows) = &self.instructions {
            let _ = writeln!(
                md,
                "\n| maneuver | C instructions per step | FMU instructions per step | FMU / C |\n\
                 |---|---:|---:|---:|"
            );
            instruction_rows(&mut md, rows);
        }
        md
    }

    /// The section of `BENCHMARKS.md`.
    pub fn markdown(&self, machine: &str) -> String {
        let mut md = String::new();
        let _ = writeln!(md, "{SECTION}\n");
        let _ = writeln!(
            md,
            "Written by `cargo xtask bench` (`cargo xtask bench --only c` rewrites this section \
             alone) on: {machine}.\n"
        );
        let _ = writeln!(
            md,
            "The C code is `{PERF_LIMIT}` beside the workspace (not part of the repository): the \
             same model (equations of motion I, Pacejka tyres) and Dormand–Prince 5(4), the \
             FMU's integrator before it chose its pair by the tolerance, written plainly, \
             compiled with `gcc -std=c99 -O2`. It is called without an FMI layer and reads no \
             outputs. The FMU is the packaged binary, driven natively as an importer does: at \
             each 1 ms communication point `fmi2SetReal` of the inputs that change, \
             `fmi2DoStep`, and `fmi2GetReal` of all {} Real outputs. At the tolerance here the \
             FMU takes Tsitouras 5(4) ([Work and precision](#work-and-precision)), with as many \
             right-hand sides per step as Dormand–Prince 5(4) (\"The same work\" below counts \
             them).\n",
            self.outputs
        );
        let _ = writeln!(
            md,
            "The maneuvers are the C bench's: **cruising** at {CRUISE_SPEED} m/s in gear {GEAR} \
             with the pedal at {CRUISE_PEDAL}, steering straight (no input changes; per step \
             after {CRUISE_WARM_UP} warm-up steps: {CRUISE_TIMED} timed steps, \
             {CRUISE_REPETITIONS} repetitions from a new start, the median of {C_BENCH_RUNS} \
             runs), and the **60 s sine steer** from {SINE_SPEED} m/s in gear {GEAR} with the \
             pedal at {SINE_PEDAL}, steering {SINE_AMPLITUDE} sin(2π {SINE_FREQUENCY} Hz t) \
             sampled at each communication point and held over the step (the median of \
             {C_BENCH_RUNS} runs; the FMU's time starts at the initialised instance, the C \
             code's includes its start). Relative tolerance {TOLERANCE:e} on both; the C code's \
             absolute tolerance is {C_ABSOLUTE_TOLERANCE:e}, the FMU's is the relative \
             tolerance times each state's nominal.\n"
        );
        let _ = writeln!(
            md,
            "### Wall time\n\n{} rounds, the C bench and the FMU taken in turns (the C bench's \
             own figures `step_cruise_ns` and `maneuver_s`, the FMU measured the same way by \
             `benches/peer/fmu_drive.c`, compiled like the C code): the median of each side, \
             and the median of the rounds' ratios.\n",
            self.rounds
        );
        let wall_table = self.table();
        let wall_only = wall_table.split("\n\n").next().unwrap_or_default();
        let _ = writeln!(md, "{}\n", wall_only.trim_end());
        if let Some((before, after)) = self.load_average {
            let _ = writeln!(
                md,
                "The 1-minute load average before the rounds: {before:.2}, after them: \
                 {after:.2}, on {} cores.\n",
                std::thread::available_parallelism().map_or(0, |n| n.get())
            );
        }

        let _ = writeln!(md, "### Instructions per step\n");
        match &self.instructions {
            Ok(rows) => {
                let _ = writeln!(
                    md,
                    "callgrind counts only each side's stepping loop (`--toggle-collect`: the \
                     C bench's `run_maneuver`, the drivers' loops in `benches/peer/`), 60 000 \
                     communication steps each, divided by the steps. Unlike the wall times \
                     these do not depend on what else runs on the machine; they are not time \
                     either (libm's instructions are slow ones, the FMI layer's fast).\n"
                );
                let _ = writeln!(md, "| maneuver | C | FMU | FMU / C |\n|---|---:|---:|---:|");
                instruction_rows(&mut md, rows);
                for (side, top) in &self.top_functions {
                    let _ = writeln!(
                        md,
                        "\nThe costliest functions of {side} on the sine steer, by their own \
                         instructions per step:\n\n| function | instructions per step |\n|---|---:|"
                    );
                    for (function, per_step) in top {
                        let _ = writeln!(md, "| `{function}` | {per_step:.0} |");
                    }
                }
                let _ = writeln!(
                    md,
                    "\nAll functions by their own and by their inclusive cost: \
                     `callgrind_annotate` of each profile, in `target/perf-limit/callgrind.*.txt`.\n"
                );
            }
            Err(reason) => {
                let _ = writeln!(md, "{reason}.\n");
            }
        }

        let _ = writeln!(md, "### The same work\n");
        let _ = writeln!(
            md,
            "| maneuver | end states, largest relative difference | accepted steps C / FMU | \
             right-hand sides C / FMU |\n|---|---:|---:|---:|"
        );
        for a in &self.agreement {
            let _ = writeln!(
                md,
                "| {} | {:.1e} | {} / {} | {} / {} |",
                a.maneuver,
                a.largest_relative_difference,
                a.c_steps.0,
                a.fmu_steps.0,
                a.c_steps.1,
                a.fmu_steps.1
            );
        }
        let _ = writeln!(
            md,
            "\nOver 60 000 communication steps each, from the drivers in `benches/peer/` run \
             natively; the FMU's counts are the sums of the solver statistics it logs after \
             each step (category logAll). The end states are x, y, v, beta, psi and w_z; where \
             the right-hand sides differ, the integrators do, and the end states differ by \
             their errors.\n"
        );
        let _ = writeln!(md, "### Commands\n");
        for command in &self.commands {
            let _ = writeln!(md, "- `{command}`");
        }
        md
    }
}

/// Writes `section` into `BENCHMARKS.md` at `path` in place of its previous one.
pub fn write_section(path: &Path, section: &str) -> Result<(), String> {
    let text = match fs::read_to_string(path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => return Err(format!("{}: {e}", path.display())),
    };
    fs::write(path, batch_bench::replace_section(&text, SECTION, section))
        .map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_compile_command_is_the_documented_one() {
        let folder = Path::new("/x/perf-limit");
        let command = compile_command(
            folder,
            &[folder.join("bench.c")],
            Path::new("/t/perf-limit/bench"),
        );
        assert_eq!(
            process::command_line(&command),
            "gcc -std=c99 -O2 -g -I /x/perf-limit /x/perf-limit/single_track.c \
             /x/perf-limit/bench.c -lm -ldl -o /t/perf-limit/bench"
        );
    }

    /// What the C reference's bench prints (its format: one "key value" line
    /// per figure, the state as 17-digit numbers).
    const BENCH_OUTPUT: &str = "rhs_pacejka_ns 275.3\nrhs_at_ns 180.0\n\
        step_cruise_ns 921.4\nstep_cruise_rhs_per_step 6.000\n\
        step_cruise_accepted_per_step 1.000\nstep_corner_ns 1250.2\n\
        maneuver_s 0.105012\nmaneuver_step_ns 1750.2\nmaneuver_rhs 420007\n\
        maneuver_accepted 60001\nmaneuver_rejected 0\n\
        final_state 1119.2437945247077 68.435812025353769 17.391267521923258 \
        -0.012344711771508225 0.011366984517624338 -0.061365196270932086\n";

    #[test]
    fn the_c_benchs_figures_are_read_by_key() {
        let figures = KeyValues::parse(BENCH_OUTPUT);
        assert_eq!(figures.value("step_cruise_ns"), Ok(921.4));
        assert_eq!(figures.value("maneuver_s"), Ok(0.105012));
        assert_eq!(figures.count("maneuver_accepted"), Ok(60001));
        let state = figures.values("final_state").unwrap();
        assert_eq!(state.len(), 6);
        assert_eq!(state[3], -0.012344711771508225);
        assert!(
            figures
                .value("final_state")
                .unwrap_err()
                .contains("6 numbers")
        );
        assert!(
            figures
                .value("step_sine_ns")
                .unwrap_err()
                .contains("step_sine_ns")
        );
        assert!(figures.count("maneuver_s").unwrap_err().contains("a count"));
    }

    #[test]
    fn lines_that_are_not_key_and_numbers_are_skipped() {
        let figures = KeyValues::parse("usage: bench\n\nsteps 60000\nfinal_state 1 nan x\n");
        assert_eq!(figures.count("steps"), Ok(60000));
        assert!(figures.values("usage:").is_err());
        assert!(figures.values("final_state").is_err());
    }

    #[test]
    fn callgrinds_collected_total_is_read_from_its_summary() {
        let stderr = "==18840== Callgrind, a call-graph generating cache profiler\n\
            ==18840== For interactive control, run 'callgrind_control -h'.\n\
            ==18840== \n==18840== Events    : Ir\n==18840== Collected : 11049567\n\
            ==18840== \n==18840== I   refs:      11,049,567\n";
        assert_eq!(callgrind_collected(stderr), Some(11_049_567));
        assert_eq!(callgrind_collected("==1== I   refs: 5\n"), None);
    }

    #[test]
    fn the_relative_difference_is_taken_per_state_against_the_larger() {
        // |100 - 101| / 101 outweighs |2 - 2.01| / 2.01; both zero counts as equal
        let difference = largest_relative_difference(&[100.0, 0.0, 2.0], &[101.0, 0.0, 2.01]);
        assert_eq!(difference, 1.0 / 101.0);
        assert!(largest_relative_difference(&[1.0], &[1.0, 2.0]).is_nan());
    }

    fn comparison(instructions: Result<Vec<Instructions>, String>) -> Comparison {
        Comparison {
            rounds: 3,
            outputs: 17,
            wall: vec![
                // the ratio is the median of the rounds' ratios: 1.5, 1.4, 2.0
                WallTime::of(
                    "cruising",
                    vec![1.0e-6, 1.0e-6, 0.5e-6],
                    vec![1.5e-6, 1.4e-6, 1.0e-6],
                ),
                WallTime::of("60 s sine steer", vec![2.0e-6; 3], vec![1.0e-6; 3]),
            ],
            load_average: Some((0.5, 1.25)),
            c_figures: CFigures {
                rhs_pacejka: 300e-9,
                rhs_at: 180e-9,
                step_cruise: 1.0e-6,
                maneuver: 0.12,
            },
            agreement: vec![Agreement {
                maneuver: "cruising",
                largest_relative_difference: 2.5e-14,
                c_steps: (60001, 360008),
                fmu_steps: (60000, 360002),
            }],
            instructions,
            commands: vec!["target/perf-limit/bench".into()],
            top_functions: vec![("the C code", vec![("st_rhs".into(), 1813.0)])],
        }
    }

    #[test]
    fn the_section_gives_each_maneuvers_ratio_of_fmu_to_c() {
        let md = comparison(Ok(vec![Instructions {
            maneuver: "60 s sine steer",
            c: 8000.0,
            fmu: 10000.0,
        }]))
        .markdown("a machine");
        assert!(md.starts_with(SECTION));
        assert!(
            md.contains("| cruising | 1.000 µs | 1.400 µs | 1.50 |"),
            "{md}"
        );
        assert!(
            md.contains("| 60 s sine steer | 2.000 µs | 1.000 µs | 0.50 |"),
            "{md}"
        );
        assert!(
            md.contains("| 60 s sine steer | 8000 | 10000 | 1.250 |"),
            "{md}"
        );
        assert!(
            md.contains("| cruising | 2.5e-14 | 60001 / 60000 | 360008 / 360002 |"),
            "{md}"
        );
        assert!(md.contains("all 17 Real outputs"));
        assert!(md.contains("| `st_rhs` | 1813 |"), "{md}");
        assert!(
            md.contains("before the rounds: 0.50, after them: 1.25"),
            "{md}"
        );
    }

    #[test]
    fn without_valgrind_the_section_says_why_there_are_no_counts() {
        let md = comparison(Err("not counted: valgrind not found".into())).markdown("m");
        assert!(md.contains("not counted: valgrind not found."));
        assert!(md.contains("| cruising | 1.000 µs | 1.400 µs | 1.50 |"));
    }

    #[test]
    fn the_costliest_functions_are_summed_over_their_source_files() {
        let annotated = "\
--------------------------------------------------------------------------------
Ir                   
--------------------------------------------------------------------------------
506,913,070 (100.0%)  PROGRAM TOTALS

--------------------------------------------------------------------------------
Ir                    file:function
--------------------------------------------------------------------------------
112,965,014 (22.30%)  ./math/../sysdeps/ieee754/dbl-64/s_atan.c:__atan_fma [/usr/lib/x86_64-linux-gnu/libm.so.6]
108,781,825 (21.47%)  /work/perf-limit/single_track.c:st_rhs [/t/perf-limit/bench]
 25,200,420 ( 4.97%)  ./math/../sysdeps/x86/fpu/fenv_private.h:__atan_fma
 14,400,084 ( 2.56%)  /rustc/abc/library/core/src/ops/arith.rs:singletrack::solver::DormandPrince<_>::integrate_from
  9,000,050 ( 1.78%)  ???:fmi2GetReal [/t/fmu/SingleTrack.so]

--------------------------------------------------------------------------------
-- Auto-annotated source: s_atan.c
--------------------------------------------------------------------------------
 99,999,999 (99.00%)  not a function line
";
        assert_eq!(
            costliest_functions(annotated, 3),
            vec![
                ("__atan_fma".to_string(), 112_965_014 + 25_200_420),
                ("st_rhs".to_string(), 108_781_825),
                (
                    "singletrack::solver::DormandPrince<_>::integrate_from".to_string(),
                    14_400_084
                ),
            ]
        );
        assert_eq!(costliest_functions("no table", 3), vec![]);
    }
}
