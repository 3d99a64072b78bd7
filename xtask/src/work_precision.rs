//! The work-precision diagram: error against cost of the packaged FMU and of
//! the same model and integrator in C ([`crate::c_peer`]) at the relative
//! tolerances 1e-3 to 1e-10 and the communication steps 1 ms and 10 ms, on
//! the C reference's sine steer; written as the section "Work and precision"
//! of `BENCHMARKS.md` with the figure `benches/work_precision.png`
//! (`--only work-precision` runs this part alone).
//!
//! One compiled driver, `benches/peer/work_precision.c`, runs both peers: the
//! C code through its `st_*` API (absolute tolerance: the relative one times
//! [`C_ABSOLUTE_PER_RELATIVE`], the ratio of the C bench's 1e-8 to its
//! 1e-6), and the FMU's binary natively (fmi2SetupExperiment with the
//! tolerance, whose absolute tolerances are it times each state's nominal;
//! per step fmi2SetReal, fmi2DoStep, fmi2GetReal of every Real output). The
//! error is measured against `benches/python/work_precision_reference.py`
//! (the tests' independent model, scipy's DOP853 at rtol 1e-13 afresh over
//! each held input), computed once per communication step and kept under
//! `target/bench/`.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::c_peer::{self, KeyValues};
use crate::package;
use crate::packaged_fmu::PackagedFmu;
use crate::process;
use crate::workspace::Workspace;

/// The heading of the section of `BENCHMARKS.md` this part writes.
pub const SECTION: &str = "## Work and precision";

/// The relative tolerances of the diagram.
pub const TOLERANCES: [f64; 8] = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10];
/// The communication steps [s].
pub const STEPS: [f64; 2] = [1e-3, 1e-2];
/// The simulated time of each run [s]: 10 s of the sine steer, five periods.
pub const DURATION: f64 = 10.0;
/// The C code's absolute tolerance per unit of relative tolerance.
pub const C_ABSOLUTE_PER_RELATIVE: f64 = 1e-2;

const DRIVER: &str = "work_precision";

/// The pairs compared, by the name `SINGLETRACK_PAIR` takes and the one
/// the documentation gives.
pub const PAIRS: [(&str, &str); 3] = [
    ("BS3", "Bogacki–Shampine 3(2)"),
    ("DP5", "Dormand–Prince 5(4)"),
    ("Tsit5", "Tsitouras 5(4)"),
];

/// Why the tolerance chooses the pair it does, after the table of the pairs.
const CHOICE: &str = "
Every 1 ms communication step is one integrator step at these tolerances: the third-order pair \
spends 4 evaluations on it (the first, as the input changed, and 3 stages), a fifth-order pair 7, \
and the third order's error stays below the tolerance down to 1e-8 (at 10 ms it is a few times \
the tolerance, as a global error over 10 s may be). From 1e-7 on, at 10 ms, it needs more steps \
than a fifth-order pair; there Tsitouras 5(4) costs what Dormand–Prince 5(4) \
costs and errs a fifth as much. Hence Bogacki–Shampine 3(2) at 1e-5 and looser, Tsitouras 5(4) \
below; and Tsitouras 5(4) at the default experiment's 1e-6 too, though the third-order pair would \
cost 4 evaluations of 7 there at 1 ms: its error would be 10^3 to 10^5 times the fifth order's \
(at 1 ms, 5.8e-9 against 9.6e-15; at 10 ms, 4.4e-6 against 1.9e-11), and the FMU's reference \
tests, its systems' closed-loop references and the figures of its README rest on the fifth \
order's accuracy at the default.
";

/// One point of the diagram.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// "FMU", "C", or a pair of [`PAIRS`] in a build of the FMU that takes it
    /// at every tolerance.
    pub peer: &'static str,
    pub step: f64,
    pub tolerance: f64,
    /// Median wall time per simulated second [s].
    pub cost: f64,
    /// Right-hand side evaluations per simulated second.
    pub evaluations: f64,
    /// The largest scaled state error over the communication points.
    pub error: f64,
}

/// Measures every point, `runs` runs each (the median counts), the FMU and
/// the C code in turns; `None` when the C reference or gcc is missing (the
/// driver is linked with the C code).
pub fn measure(
    workspace: &Workspace,
    python: &Path,
    archive: &Path,
    runs: usize,
) -> Result<Option<Vec<Point>>, String> {
    let source = workspace
        .root()
        .join("benches/peer")
        .join(format!("{DRIVER}.c"));
    let Some(driver) = c_peer::compile(workspace, DRIVER, &[source])? else {
        return Ok(None);
    };
    let fmu = PackagedFmu::load(archive, &workspace.unpacked_binaries())?;
    let binary = workspace
        .unpacked_binaries()
        .join(format!("{}.so", fmu.model_identifier));
    let references = c_peer::References::of(&fmu)?.driver_arguments();
    let runs = runs.clamp(1, 31).to_string();
    let pinned = PAIRS
        .iter()
        .map(|&(pair, _)| pinned_binary(workspace, pair).map(|binary| (pair, binary)))
        .collect::<Result<Vec<_>, _>>()?;
    let mut points = Vec::new();
    for step in STEPS {
        let reference = reference(workspace, python, step)?;
        for tolerance in TOLERANCES {
            let common = |peer: &str| {
                let mut command = Command::new(&driver);
                command
                    .arg(peer)
                    .arg(&reference)
                    .arg(DURATION.to_string())
                    .arg(step.to_string())
                    .arg(&runs)
                    .arg(format!("{tolerance:e}"));
                command
            };
            let of_fmu = |binary: &Path| {
                let mut command = common("fmu");
                command
                    .arg(binary)
                    .arg(&fmu.description.guid)
                    .args(&references);
                command
            };
            let mut c = common("c");
            c.arg(format!("{:e}", tolerance * C_ABSOLUTE_PER_RELATIVE));
            let mut peers = vec![("FMU", of_fmu(&binary)), ("C", c)];
            peers.extend(pinned.iter().map(|(pair, binary)| (*pair, of_fmu(binary))));
            for (peer, mut command) in peers {
                let values = KeyValues::parse(&process::capture_stdout(&mut command)?);
                let point = Point {
                    peer,
                    step,
                    tolerance,
                    cost: values.value("seconds")? / DURATION,
                    evaluations: values.value("evaluations")? / DURATION,
                    error: values.value("error")?,
                };
                println!(
                    "{peer:>5}, step {step:e} s, tolerance {tolerance:e}: {:.3} ms/s, {:.0} evaluations/s, error {:.2e}",
                    1e3 * point.cost,
                    point.evaluations,
                    point.error
                );
                points.push(point);
            }
        }
    }
    Ok(Some(points))
}

/// The FMU's binary with its integrator pinned to `pair` at every tolerance
/// (`SINGLETRACK_PAIR`, read when the crate compiles), built like the
/// packaged one into `target/perf-limit/pairs/` and kept there as
/// `SingleTrack-<pair>.so`: one cargo run per pair, each rebuilding the FMU
/// crate alone.
fn pinned_binary(workspace: &Workspace, pair: &str) -> Result<PathBuf, String> {
    let target_dir = c_peer::output_dir(workspace).join("pairs");
    let built = c_peer::fmu_library(workspace, &target_dir, (package::PAIR_VARIABLE, pair))?;
    let kept = target_dir.join(format!("SingleTrack-{pair}.so"));
    fs::copy(&built, &kept).map_err(|e| {
        format!(
            "could not copy {} to {}: {e}",
            built.display(),
            kept.display()
        )
    })?;
    Ok(kept)
}

/// The reference solution on the grid of `step`: `target/bench/work_precision_reference_<step>.csv`,
/// computed if absent or older than the script.
fn reference(workspace: &Workspace, python: &Path, step: f64) -> Result<PathBuf, String> {
    let script = workspace
        .root()
        .join("benches/python/work_precision_reference.py");
    let folder = workspace.bench_dir();
    fs::create_dir_all(&folder).map_err(|e| format!("{}: {e}", folder.display()))?;
    let csv = folder.join(format!("work_precision_reference_{DURATION}s_{step:e}.csv"));
    let modified = |path: &Path| fs::metadata(path).and_then(|m| m.modified()).ok();
    if modified(&csv).is_some() && modified(&csv) >= modified(&script) {
        return Ok(csv);
    }
    println!(
        "the reference solution for {step:e} s steps (scipy DOP853, rtol 1e-13; about a minute)"
    );
    let mut command = Command::new(python);
    command
        .arg(&script)
        .arg(&csv)
        .arg(DURATION.to_string())
        .arg(step.to_string());
    process::run(&mut command)?;
    Ok(csv)
}

/// Writes the points as CSV under `target/bench/` and draws the diagram
/// into `benches/work_precision.png`; whether it was drawn.
pub fn plot(workspace: &Workspace, python: &Path, points: &[Point]) -> Result<bool, String> {
    let csv = workspace.bench_dir().join("work_precision.csv");
    let mut text = String::from("peer,step_s,tolerance,cost_s_per_s,evaluations_per_s,error\n");
    for p in points.iter().filter(|p| p.peer == "FMU" || p.peer == "C") {
        let _ = writeln!(
            text,
            "{},{:e},{:e},{:e},{:e},{:e}",
            p.peer, p.step, p.tolerance, p.cost, p.evaluations, p.error
        );
    }
    fs::write(&csv, text).map_err(|e| format!("{}: {e}", csv.display()))?;
    let script = workspace
        .root()
        .join("benches/python/plot_work_precision.py");
    let figure = workspace.root().join("benches/work_precision.png");
    let mut command = Command::new(python);
    command.arg(script).arg(&csv).arg(&figure);
    match process::run(&mut command) {
        Ok(()) => Ok(true),
        Err(error) => {
            eprintln!("warning: the work-precision figure was not drawn: {error}");
            Ok(false)
        }
    }
}

/// The cost of `peer` at `step` for the error `error`, interpolated
/// log-log between its two points that bracket it (None outside its range).
fn cost_at_error(points: &[Point], peer: &str, step: f64, error: f64) -> Option<f64> {
    let mut curve: Vec<&Point> = points
        .iter()
        .filter(|p| p.peer == peer && p.step == step && p.error > 0.0)
        .collect();
    curve.sort_by(|a, b| b.error.total_cmp(&a.error));
    curve.windows(2).find_map(|w| {
        let (a, b) = (w[0], w[1]);
        (a.error >= error && error >= b.error).then(|| {
            if a.error == b.error {
                return a.cost.min(b.cost);
            }
            let s = (error.ln() - a.error.ln()) / (b.error.ln() - a.error.ln());
            (a.cost.ln() + s * (b.cost.ln() - a.cost.ln())).exp()
        })
    })
}

/// The table of the pairs, each in a build that takes it at every
/// tolerance: evaluations per simulated second and error per step and
/// tolerance (empty without those points).
fn pairs_table(points: &[Point]) -> String {
    let find = |peer: &str, step: f64, tolerance: f64| {
        points
            .iter()
            .find(|p| p.peer == peer && p.step == step && p.tolerance == tolerance)
    };
    if !PAIRS
        .iter()
        .all(|&(pair, _)| points.iter().any(|p| p.peer == pair))
    {
        return String::new();
    }
    let mut text = String::from(
        "\nThe pair the FMU takes is chosen by the tolerance (`Method::for_tolerance` in \
         `src/solver.rs`). Each pair alone, in a build of the FMU that takes it at every \
         tolerance (`SINGLETRACK_PAIR`; evaluations per simulated second, error):\n\n| step | tolerance |",
    );
    for (_, name) in PAIRS {
        let _ = write!(text, " {name} |");
    }
    text.push_str("\n|---:|---:|---:|---:|---:|\n");
    for step in STEPS {
        for tolerance in TOLERANCES {
            let _ = write!(text, "| {} ms | {tolerance:.0e} |", step * 1e3);
            for (pair, _) in PAIRS {
                match find(pair, step, tolerance) {
                    Some(p) => {
                        let _ = write!(text, " {:.0}, {:.1e} |", p.evaluations, p.error);
                    }
                    None => text.push_str(" – |"),
                }
            }
            text.push('\n');
        }
    }
    text
}

/// The section "Work and precision" of `BENCHMARKS.md`: `points` as a table,
/// or why it was not measured.
pub fn markdown(points: Option<&[Point]>, figure: bool) -> String {
    let mut text = format!("{SECTION}\n\n");
    let Some(points) = points else {
        let _ = writeln!(
            text,
            "Not measured: the driver `benches/peer/{DRIVER}.c` is linked with the C code of `{}`, \
             which was not found (or gcc is missing).",
            c_peer::PERF_LIMIT
        );
        return text;
    };
    if figure {
        text.push_str("![error against cost per simulated second](benches/work_precision.png)\n\n");
    }
    let _ = writeln!(
        text,
        "The C reference's sine steer (20 m/s, gear 4, pedal 0.0885, delta = 0.03 sin(2 pi 0.5 t) \
         sampled at each communication point and held) for {DURATION} s. Cost: the median wall time \
         per simulated second, from the initialised instance or solver to the last step; the FMU's \
         includes fmi2SetReal, fmi2DoStep and fmi2GetReal of every output at each step. Error: the \
         largest `|y_i - ref_i| / (nominal_i + |ref_i|)` over the communication points and the six \
         states (nominals 1, 1, 10, 0.1, 0.1, 0.1), against the model of `tests/python/reference_model.py` \
         integrated by scipy's DOP853 at rtol 1e-13 afresh over each held input. The FMU's absolute \
         tolerances are the relative one times each state's nominal; the C code's absolute \
         tolerance is the relative one times {C_ABSOLUTE_PER_RELATIVE}, as its bench sets 1e-8 at 1e-6.\n"
    );
    text.push_str(
        "| step | tolerance | FMU per simulated second | FMU evaluations/s | FMU error | C per simulated second | C evaluations/s | C error | C cost at the FMU's error / FMU cost |\n\
         |---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for step in STEPS {
        for tolerance in TOLERANCES {
            let find = |peer: &str| {
                points
                    .iter()
                    .find(|p| p.peer == peer && p.step == step && p.tolerance == tolerance)
            };
            let (Some(f), Some(c)) = (find("FMU"), find("C")) else {
                continue;
            };
            let advantage = cost_at_error(points, "C", step, f.error)
                .map_or("–".to_string(), |cost| format!("{:.2}", cost / f.cost));
            let _ = writeln!(
                text,
                "| {} ms | {tolerance:.0e} | {:.2} ms | {:.0} | {:.1e} | {:.2} ms | {:.0} | {:.1e} | {advantage} |",
                step * 1e3,
                f.cost * 1e3,
                f.evaluations,
                f.error,
                c.cost * 1e3,
                c.evaluations,
                c.error
            );
        }
    }
    text.push_str(&pairs_table(points));
    text.push_str(CHOICE);
    text.push_str(
        "\nThe last column is what the C code would pay for the FMU's error (its cost interpolated \
         log-log between its two points that bracket that error; – where the C code never reaches \
         it or is never that coarse) over what the FMU pays: above 1, the FMU is the more accurate \
         for the cost.\n",
    );
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(peer: &'static str, tolerance: f64, cost: f64, error: f64) -> Point {
        Point {
            peer,
            step: 1e-3,
            tolerance,
            cost,
            evaluations: 0.0,
            error,
        }
    }

    #[test]
    fn the_cost_at_an_error_is_interpolated_log_log_between_the_bracketing_points() {
        let points = [
            point("C", 1e-3, 1e-3, 1e-4),
            point("C", 1e-4, 1e-2, 1e-8),
            point("FMU", 1e-3, 5e-4, 1e-6),
        ];
        // 1e-6 is half-way between 1e-4 and 1e-8 in log: half-way in log cost too.
        let cost = cost_at_error(&points, "C", 1e-3, 1e-6).unwrap();
        assert!((cost - 10f64.powf(-2.5)).abs() < 1e-12, "{cost}");
        assert_eq!(cost_at_error(&points, "C", 1e-3, 1e-9), None);
        assert_eq!(cost_at_error(&points, "C", 1e-2, 1e-6), None);
    }

    #[test]
    fn the_section_has_a_row_per_step_and_tolerance_with_both_peers_and_one_per_pair() {
        let peers = ["FMU", "C"].into_iter().chain(PAIRS.map(|(pair, _)| pair));
        let points: Vec<Point> = peers
            .flat_map(|peer| {
                STEPS.iter().flat_map(move |&step| {
                    TOLERANCES.iter().map(move |&tolerance| Point {
                        peer,
                        step,
                        tolerance,
                        cost: 1e-3,
                        evaluations: 4000.0,
                        error: tolerance,
                    })
                })
            })
            .collect();
        let rows = |text: &str| {
            text.lines()
                .filter(|l| l.starts_with("| 1") && l.contains(" ms |"))
                .count()
        };
        let text = markdown(Some(&points), true);
        assert!(text.starts_with(SECTION));
        let (measured, pairs) = text.split_at(text.find("The pair the FMU takes").unwrap());
        assert_eq!(rows(measured), STEPS.len() * TOLERANCES.len());
        assert_eq!(rows(pairs), STEPS.len() * TOLERANCES.len());
        assert!(pairs.contains("| 10 ms | 1e-7 | 4000, 1.0e-7 | 4000, 1.0e-7 | 4000, 1.0e-7 |"));
        assert!(text.contains("benches/work_precision.png"));
        // without the pinned builds' points there is no table of the pairs
        let peers_only: Vec<Point> = points
            .into_iter()
            .filter(|p| p.peer == "FMU" || p.peer == "C")
            .collect();
        assert!(!markdown(Some(&peers_only), true).contains("The pair the FMU takes"));
        assert!(markdown(None, false).contains("Not measured"));
    }
}
