//! The batch part of `cargo xtask bench` (alone: `cargo xtask bench --only
//! batch`): the batch runner's throughput (`benches/python/batch_bench.py`:
//! serial loop, Dask with 1 and 2 worker processes, the overhead per task,
//! the memory per worker, the projection to a 100 000-run study), the two
//! shipped studies at full size through the runner on a local cluster of 2
//! workers into `target/batch/<study>/`, their plots into `examples/img/`,
//! and the section "Batch studies" of `BENCHMARKS.md`, which replaces the
//! previous one and leaves the rest of the file as it is.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use serde_json::Value;

use crate::process;
use crate::workspace::Workspace;

/// The heading of the section this module writes into `BENCHMARKS.md`.
pub const SECTION: &str = "## Batch studies";

/// The studies shipped in `examples/studies/`, run at full size.
const STUDIES: [&str; 2] = ["lane_change_monte_carlo", "handling_map"];

/// The workers of the local cluster the studies run on.
const STUDY_WORKERS: usize = 2;

/// The car's and the driver's FMI 2.0 archives the runs use.
pub struct Fmus {
    pub car: PathBuf,
    pub driver: PathBuf,
}

/// One shipped study as run: its wall time (cluster start-up included) and
/// what `benches/python/batch_results.py` reports of its results.
struct StudyRun {
    name: &'static str,
    wall_s: f64,
    results: Value,
    figure: bool,
}

/// Measures the throughput, runs both studies, draws their plots and
/// returns the Markdown of the section (heading included).
pub fn run(
    workspace: &Workspace,
    python: &Path,
    fmus: &Fmus,
    machine: &str,
) -> Result<String, String> {
    for fmu in [&fmus.car, &fmus.driver] {
        if !fmu.is_file() {
            return Err(format!(
                "{} does not exist: `cargo xtask fmu` writes the FMUs (or set SINGLETRACK_FMU \
                 and SINGLETRACK_DRIVER_FMU)",
                fmu.display()
            ));
        }
    }
    println!("\n==> batch runner: throughput (serial, Dask 1 and 2 workers)");
    let bench = run_json(
        Command::new(python)
            .arg(workspace.root().join("benches/python/batch_bench.py"))
            .arg(&fmus.car)
            .arg(&fmus.driver),
    )?;

    let mut studies = Vec::new();
    for name in STUDIES {
        println!("\n==> batch study {name}, full size, {STUDY_WORKERS} workers");
        let out = batch_dir(workspace, name);
        if out.exists() {
            fs::remove_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
        }
        let start = Instant::now();
        process::run(
            Command::new(python)
                .current_dir(workspace.root())
                .arg(workspace.root().join("examples/batch.py"))
                .arg(study_file(workspace, name))
                .arg("--out")
                .arg(&out)
                .args(["--workers", &STUDY_WORKERS.to_string()])
                .arg("--fmu")
                .arg(&fmus.car)
                .arg("--driver-fmu")
                .arg(&fmus.driver),
        )?;
        let wall_s = start.elapsed().as_secs_f64();
        let image = image_path(workspace, name);
        let figure = match process::run(
            Command::new(python)
                .current_dir(workspace.root())
                .arg(workspace.root().join("examples/batch_plots.py"))
                .arg(&out)
                .arg("--out")
                .arg(&image),
        ) {
            Ok(()) => true,
            Err(error) => {
                eprintln!("warning: the plot of {name} was not drawn: {error}");
                false
            }
        };
        let results = run_json(
            Command::new(python)
                .arg(workspace.root().join("benches/python/batch_results.py"))
                .arg(study_file(workspace, name))
                .arg(&out),
        )?;
        studies.push(StudyRun {
            name,
            wall_s,
            results,
            figure,
        });
    }
    section(&bench, &studies, machine)
}

/// `examples/studies/<study>.toml`.
fn study_file(workspace: &Workspace, study: &str) -> PathBuf {
    workspace
        .root()
        .join("examples")
        .join("studies")
        .join(format!("{study}.toml"))
}

/// `target/batch/<study>/`: where a study's results go, fresh at each run.
fn batch_dir(workspace: &Workspace, study: &str) -> PathBuf {
    workspace.target_dir().join("batch").join(study)
}

/// `examples/img/<study>.png`.
fn image_path(workspace: &Workspace, study: &str) -> PathBuf {
    workspace
        .root()
        .join("examples")
        .join("img")
        .join(format!("{study}.png"))
}

/// Runs a script that prints one JSON object on its last line of stdout
/// (its other output, a progress report, passes to the terminal).
fn run_json(command: &mut Command) -> Result<Value, String> {
    println!("$ {}", process::command_line(command));
    let output = command
        .stderr(std::process::Stdio::inherit())
        .output()
        .map_err(|e| format!("could not start `{}`: {e}", process::command_line(command)))?;
    if !output.status.success() {
        return Err(format!(
            "`{}` {}",
            process::command_line(command),
            process::describe_status(output.status)
        ));
    }
    let stdout = String::from_utf8_lossy(&output.stdout);
    let last = stdout.lines().rev().find(|line| line.starts_with('{'));
    last.ok_or_else(|| {
        format!(
            "`{}` printed no JSON object:\n{stdout}",
            process::command_line(command)
        )
    })
    .and_then(|line| {
        serde_json::from_str(line).map_err(|e| {
            format!(
                "`{}` printed a line that is not JSON ({e}): {line}",
                process::command_line(command)
            )
        })
    })
}

/// The number at `path` (keys separated by `/`) in `value`.
fn number(value: &Value, path: &str) -> Result<f64, String> {
    let mut at = value;
    for key in path.split('/') {
        at = match key.parse::<usize>() {
            Ok(index) => at.get(index),
            Err(_) => at.get(key),
        }
        .ok_or_else(|| format!("the report has no `{path}` (no `{key}`)"))?;
    }
    at.as_f64()
        .ok_or_else(|| format!("`{path}` in the report is not a number: {at}"))
}

fn array<'a>(value: &'a Value, key: &str) -> Result<&'a Vec<Value>, String> {
    value
        .get(key)
        .and_then(Value::as_array)
        .ok_or_else(|| format!("the report has no list `{key}`"))
}

/// A duration [s] in the unit that reads best.
fn duration(seconds: f64) -> String {
    if seconds.is_nan() {
        "—".into()
    } else if seconds < 0.0 {
        // a difference of two measurements that came out the other way
        format!("−{}", duration(-seconds))
    } else if seconds >= 3600.0 {
        format!("{:.1} h", seconds / 3600.0)
    } else if seconds >= 120.0 {
        format!("{:.1} min", seconds / 60.0)
    } else if seconds >= 10.0 {
        format!("{seconds:.1} s")
    } else if seconds >= 1.0 {
        format!("{seconds:.2} s")
    } else if seconds >= 1e-3 {
        format!("{:.2} ms", seconds * 1e3)
    } else {
        format!("{:.0} µs", seconds * 1e6)
    }
}

/// A whole number with its thousands apart: 100 000.
fn thousands(value: f64) -> String {
    let digits = format!("{:.0}", value.abs());
    let mut grouped = String::new();
    for (i, digit) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            grouped.push(' ');
        }
        grouped.push(digit);
    }
    if value < 0.0 {
        format!("-{grouped}")
    } else {
        grouped
    }
}

/// The worker processes' resident sets [MB], as "a" or "a, b".
fn megabytes(list: &Value) -> String {
    list.as_array()
        .map(|values| {
            values
                .iter()
                .filter_map(Value::as_f64)
                .map(|mb| format!("{mb:.0}"))
                .collect::<Vec<_>>()
                .join(", ")
        })
        .unwrap_or_default()
}

/// The section's Markdown from the throughput report and the studies' results.
fn section(bench: &Value, studies: &[StudyRun], machine: &str) -> Result<String, String> {
    let mut md = String::new();
    let serial = &bench["serial"];
    let runs = number(serial, "runs")?;
    let repeats = number(serial, "repeats")?;
    let _ = writeln!(md, "{SECTION}\n");
    let _ = writeln!(
        md,
        "Written by `cargo xtask bench` (`cargo xtask bench --only batch` rewrites this section \
         alone) on: {machine}. The batch runner is `examples/batch.py` (docs/batch.md).\n"
    );
    let _ = writeln!(md, "### Throughput\n");
    let _ = writeln!(
        md,
        "The lane change (car and driver FMUs, {} s at {} ms communication steps) over the \
         variants of `{}` with {} samples per speed: {runs} runs per measurement, each into a \
         fresh output folder (Parquet written), the median of {repeats} \
         (`benches/python/batch_bench.py`; the modes take turns, round by round). The clusters \
         are `LocalCluster`s of one-thread worker processes, started beforehand. The machine's \
         1-minute load average before the measurements: {:.2}, after them: {:.2} (the bench \
         itself keeps up to three processes busy).\n",
        number(bench, "stop_s")?,
        number(bench, "step_s")? * 1e3,
        bench["study"].as_str().unwrap_or("?"),
        number(bench, "samples_per_speed")?,
        number(bench, "load_average/0")?,
        number(bench, "load_average/1")?
    );
    let _ = writeln!(
        md,
        "| mode | runs per task | runs/s | per run | one run alone (median) | overhead per run | client CPU per run | memory per worker (RSS after the runs) | growth per 1000 runs |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    let serial_per_run = number(serial, "per_run_s")?;
    let _ = writeln!(
        md,
        "| serial loop (this process, one instance per FMU, reset between runs) | — | {:.2} | {} | {} | — | — | — | — |",
        number(serial, "runs_per_s")?,
        duration(serial_per_run),
        duration(number(serial, "run_median_s")?)
    );
    for key in ["dask_1", "dask_2", "dask_2_single"] {
        let dask = &bench[key];
        let workers = number(dask, "workers")?;
        // the worker time a run takes beyond the serial loop's run
        let overhead = workers * number(dask, "per_run_s")? - serial_per_run;
        let memory = if dask["worker_rss_after_mb"].is_array() {
            format!(
                "{} MB | {:+.1} MB",
                megabytes(&dask["worker_rss_after_mb"]),
                number(dask, "worker_growth_mb_per_1000_runs")?
            )
        } else {
            "(the cluster of the row above) | —".to_string()
        };
        let _ = writeln!(
            md,
            "| Dask, {workers} worker process{}{} | {} | {:.2} | {} | {} | {} | {} | {memory} |",
            if workers > 1.0 { "es" } else { "" },
            if key.ends_with("single") {
                ", a task per run"
            } else {
                ""
            },
            number(dask, "runs_per_task")?,
            number(dask, "runs_per_s")?,
            duration(number(dask, "per_run_s")?),
            duration(number(dask, "run_median_s")?),
            duration(overhead),
            duration(number(dask, "client_cpu_per_run_s")?),
        );
    }
    let _ = writeln!(
        md,
        "\n\"One run alone\" is the maneuver's own time where it ran (the runner's `seconds`: \
         reset, initialisation and steps, without storing the result). \
         The runner groups a study's runs into tasks (docs/batch.md, \"Tasks\"); the last row \
         is the same cluster with a task per run. The overhead per run is \
         N × (time per run) − the serial loop's time per run: with \
         one worker, what Dask adds to each run (sending the variant, running it in the worker, \
         shipping its figures and time series back to the client, which writes them); with two \
         on this {}-core machine it includes the contention of the workers, the scheduler and the \
         client for the cores. The scheduler's own cost per task, from {} trivial tasks \
         (`client.map` of a function returning its argument): {} with 1 worker, {} with 2. The \
         client (the process that receives every result and writes the Parquet files, and with a \
         `LocalCluster` also runs the scheduler) spends {} of CPU per second when the cluster is \
         idle (1 worker; {} with 2: the scheduler's heartbeats and monitoring, a cost per second \
         and per worker that a separate scheduler process carries on a real cluster), and beyond \
         that {} of CPU per run (the column above; {} of it in its main thread, where the runner \
         stores the results, {} with a task per run); its RSS is {:.0} MB. The workers' RSS before the first study: {} MB \
         (1 worker), {} MB (2 workers). Starting the cluster takes {} (1 worker), {} (2 workers).\n",
        number(bench, "cores")?,
        number(&bench["dask_1"], "trivial_tasks")?,
        duration(number(&bench["dask_1"], "scheduler_per_task_s")?),
        duration(number(&bench["dask_2"], "scheduler_per_task_s")?),
        duration(number(&bench["dask_1"], "client_idle_cpu_per_s")?),
        duration(number(&bench["dask_2"], "client_idle_cpu_per_s")?),
        duration(number(bench, "client_cpu_per_run_s")?),
        duration(number(bench, "client_main_thread_cpu_per_run_s")?),
        duration(number(&bench["dask_2_single"], "client_cpu_per_run_s")?),
        number(bench, "client_rss_mb")?,
        megabytes(&bench["dask_1"]["worker_rss_before_mb"]),
        megabytes(&bench["dask_2"]["worker_rss_before_mb"]),
        duration(number(&bench["dask_1"], "startup_s")?),
        duration(number(&bench["dask_2"], "startup_s")?),
    );

    let projection = &bench["projection"];
    let projected_runs = number(projection, "runs")?;
    let c = number(projection, "c_per_run_s")?;
    let s = number(projection, "s_scheduler_per_task_s")?;
    let k = number(projection, "k_client_per_run_s")?;
    let _ = writeln!(
        md,
        "### A study of {} runs on N workers\n",
        thousands(projected_runs)
    );
    let _ = writeln!(
        md,
        "Projected as T(N) = n · max(c / N, s / K, k): n = {} runs, c = {} per run on \
         one Dask worker (measured above, the runner's fixed costs per study included), s = {} \
         the scheduler's time per task and K the runs per task the runner gives the study on N \
         workers (s / K: the throughput no number of workers exceeds), k = {} the \
         client's CPU time per run beyond its idle time (every result passes through it; \
         measured with the scheduler in the same process, so on the safe side). It assumes one core per \
         worker and a network that carries each run's results (its time series: {:.0} rows) \
         without delay; the cluster's start-up is not included.\n",
        thousands(projected_runs),
        duration(c),
        duration(s),
        duration(k),
        number(bench, "stop_s")? / number(bench, "step_s")? + 1.0
    );
    let _ = writeln!(
        md,
        "| workers | runs per task | projected wall time | runs/s | bound by |\n|---:|---:|---:|---:|---|"
    );
    for row in array(projection, "rows")? {
        let seconds = number(row, "seconds")?;
        let bound = match row["bound"].as_str().unwrap_or("") {
            "workers" => "the workers (c / N)",
            "scheduler" => "the scheduler (s / K)",
            "client" => "the client (k)",
            other => other,
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.0} | {bound} |",
            number(row, "workers")?,
            number(row, "runs_per_task")?,
            duration(seconds),
            projected_runs / seconds
        );
    }
    let measured_2 = number(&bench["dask_2"], "runs_per_s")?;
    let _ = writeln!(
        md,
        "\nCheck on this machine: 2 workers ran {measured_2:.2} runs/s, the model says {:.2} \
         (with the client and the scheduler on the same {} cores as the workers).\n",
        1.0 / (c / 2.0)
            .max(s / number(&bench["dask_2"], "runs_per_task")?)
            .max(k),
        number(bench, "cores")?
    );

    for study in studies {
        study_section(&mut md, study)?;
    }
    Ok(md)
}

/// The counts of a study's runs, as a sentence.
fn counts(results: &Value, wall_s: f64) -> Result<String, String> {
    let runs = number(results, "runs")?;
    Ok(format!(
        "{} runs in {} on {STUDY_WORKERS} workers ({:.1} runs/s, cluster start-up \
         included): {} ok, {} failed (fmi2Error or a refused value), {} past the time limit.",
        thousands(runs),
        duration(wall_s),
        runs / wall_s,
        thousands(number(results, "ok")?),
        thousands(number(results, "error")?),
        thousands(number(results, "timeout")?)
    ))
}

fn study_section(md: &mut String, study: &StudyRun) -> Result<(), String> {
    let results = &study.results;
    let title = results["title"].as_str().unwrap_or(study.name);
    let _ = writeln!(md, "### {title}\n");
    if let Some(description) = results["description"].as_str() {
        let stop = if description.ends_with('.') { "" } else { "." };
        let _ = writeln!(md, "{description}{stop}\n");
    }
    let _ = writeln!(
        md,
        "`examples/studies/{}.toml`, {}\n",
        study.name,
        counts(results, study.wall_s)?
    );
    if let Some(note) = results["note"].as_str() {
        let _ = writeln!(md, "{note}\n");
    }
    if study.figure {
        let _ = writeln!(md, "![{title}](examples/img/{}.png)\n", study.name);
    }
    let header = array(results, "header")?;
    let cells: Vec<String> = header
        .iter()
        .map(|h| h.as_str().unwrap_or("").to_string())
        .collect();
    let _ = writeln!(md, "| {} |", cells.join(" | "));
    let _ = writeln!(
        md,
        "|{}|",
        (0..cells.len())
            .map(|column| if column == 0 { "---" } else { "---:" })
            .collect::<Vec<_>>()
            .join("|")
    );
    for row in array(results, "rows")? {
        let cells: Vec<String> = row
            .as_array()
            .map(|cells| {
                cells
                    .iter()
                    .map(|c| c.as_str().map_or_else(|| c.to_string(), str::to_string))
                    .collect()
            })
            .unwrap_or_default();
        let _ = writeln!(md, "| {} |", cells.join(" | "));
    }
    let _ = writeln!(md);
    Ok(())
}

/// Where the section `heading` of `text` starts (its heading's line) and
/// ends (the next heading of the same level, or the end of the text).
fn section_span(text: &str, heading: &str) -> Option<(usize, usize)> {
    let start = text.match_indices(heading).map(|(at, _)| at).find(|&at| {
        (at == 0 || text[..at].ends_with('\n'))
            && text[at + heading.len()..].starts_with(['\n', '\r'])
    })?;
    let after = start + heading.len();
    let end = text[after..]
        .find("\n## ")
        .map_or(text.len(), |at| after + at + 1);
    Some((start, end))
}

/// `text` with its section `heading` replaced by `section`, or with
/// `section` appended when it has none.
pub fn replace_section(text: &str, heading: &str, section: &str) -> String {
    let section = section.trim_end();
    match section_span(text, heading) {
        Some((start, end)) => {
            let rest = &text[end..];
            let separator = if rest.is_empty() { "\n" } else { "\n\n" };
            format!("{}{section}{separator}{rest}", &text[..start])
        }
        None if text.trim().is_empty() => format!("{section}\n"),
        None => format!("{}\n\n{section}\n", text.trim_end()),
    }
}

/// The section `heading` of `text`, if it has one.
pub fn find_section<'a>(text: &'a str, heading: &str) -> Option<&'a str> {
    section_span(text, heading).map(|(start, end)| text[start..end].trim_end())
}

/// Writes `section` into the file `path` in place of its previous one.
pub fn write_section(path: &Path, section: &str) -> Result<(), String> {
    let text = match fs::read_to_string(path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => return Err(format!("{}: {e}", path.display())),
    };
    fs::write(path, replace_section(&text, SECTION, section))
        .map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    const BEFORE: &str = "# Benchmarks\n\n## Targets\n\n| a |\n\n## Batch studies\n\nold\n\n### Throughput\n\nold table\n\n## Scaling\n\nkept\n";

    #[test]
    fn a_section_is_replaced_up_to_the_next_heading_of_its_level() {
        let after = replace_section(BEFORE, SECTION, "## Batch studies\n\nnew\n");
        assert_eq!(
            after,
            "# Benchmarks\n\n## Targets\n\n| a |\n\n## Batch studies\n\nnew\n\n## Scaling\n\nkept\n"
        );
    }

    #[test]
    fn a_missing_section_is_appended_and_a_last_one_replaced_to_the_end() {
        let text = "# Benchmarks\n\n## Scaling\n\nkept\n";
        let once = replace_section(text, SECTION, "## Batch studies\n\nfirst\n");
        assert_eq!(
            once,
            "# Benchmarks\n\n## Scaling\n\nkept\n\n## Batch studies\n\nfirst\n"
        );
        let twice = replace_section(&once, SECTION, "## Batch studies\n\nsecond");
        assert_eq!(
            twice,
            "# Benchmarks\n\n## Scaling\n\nkept\n\n## Batch studies\n\nsecond\n"
        );
    }

    #[test]
    fn a_heading_that_only_starts_like_the_section_is_not_it() {
        let text = "## Batch studies of old\n\nx\n";
        assert_eq!(find_section(text, SECTION), None);
        assert_eq!(
            find_section(BEFORE, SECTION),
            Some("## Batch studies\n\nold\n\n### Throughput\n\nold table")
        );
    }

    #[test]
    fn thousands_are_set_apart() {
        assert_eq!(thousands(100_000.0), "100 000");
        assert_eq!(thousands(1400.0), "1 400");
        assert_eq!(thousands(999.0), "999");
        assert_eq!(thousands(-1_234_567.0), "-1 234 567");
    }

    #[test]
    fn durations_take_the_unit_that_reads_best_and_keep_a_negative_sign() {
        assert_eq!(duration(13_680.0), "3.8 h");
        assert_eq!(duration(1_518.0), "25.3 min");
        assert_eq!(duration(0.12139), "121.39 ms");
        assert_eq!(duration(-0.004242), "−4.24 ms");
        assert_eq!(duration(0.000_5), "500 µs");
        assert_eq!(duration(f64::NAN), "—");
    }

    #[test]
    fn numbers_are_found_by_their_path() {
        let report: Value = serde_json::from_str(r#"{"a": {"b": [1, 2.5]}}"#).unwrap();
        assert_eq!(number(&report, "a/b/1"), Ok(2.5));
        assert!(number(&report, "a/c").unwrap_err().contains("no `c`"));
    }
}
