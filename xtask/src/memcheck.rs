//! `cargo xtask memcheck [--cycles N]`: the test kit's scenario (`tests/kit`,
//! its `memcheck-loop` binary, which calls every function of both interfaces
//! of FMI 2.0 and every function of FMI 3.0 in each cycle) run under
//! valgrind's memcheck, which fails on memory that the FMU leaks and on any
//! invalid memory access or use of uninitialised memory.
//!
//! The loop is built with cargo and loads the binary of the packaged FMU from
//! each archive: the FMI 2.0 one it is given, and the FMI 3.0 one
//! (`$SINGLETRACK_FMU3`, else `<name>-fmi3.fmu` beside the FMI 2.0 one).
//! Each cycle of the loop runs the driver FMU as well (its FMI 2.0 and 3.0
//! archives `$SINGLETRACK_DRIVER_FMU` and `$SINGLETRACK_DRIVER_FMU3`, else
//! beside the car's): instances of both versions, steps through shifts,
//! FMU states, the bad calls of its tests. Valgrind's own output
//! goes to `target/memcheck/valgrind.log`; its summaries are parsed from there
//! and printed, and the whole log is printed when the check fails.

use std::env;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use crate::process;
use crate::system_packages;
use crate::workspace::Workspace;

/// Cycles for `cargo xtask test` and the default of `cargo xtask memcheck`:
/// enough that a leak of one cycle shows as a thousand blocks (the driver's,
/// one cycle in ten of the car's, as a hundred). The car's scenario takes
/// about 85 s of them under valgrind on two busy cores; a driver cycle costs
/// several car cycles, mostly the course it builds at the end of each of its
/// three initialisations.
pub const TEST_SUITE_CYCLES: u64 = 1000;

/// Cycles for the long run documented in the README.
pub const LONG_RUN_CYCLES: u64 = 100_000;

/// The test kit's package and its binary that loops over the scenario.
const KIT_PACKAGE: &str = "fmu-test-kit";
const LOOP_BINARY: &str = "memcheck-loop";

/// Valgrind's exit status when it found an error; the loop driver itself
/// exits with 0 or 1.
const VALGRIND_ERROR_EXIT_CODE: i32 = 99;

/// Printed at most when the check fails: more is in the log file.
const MAX_LOG_LINES_SHOWN: usize = 400;

/// Valgrind's arguments before the program.
fn valgrind_arguments(log: &Path) -> Vec<String> {
    vec![
        "--tool=memcheck".into(),
        // Every leaked block with the stack that allocated it.
        "--leak-check=full".into(),
        "--show-leak-kinds=definite,indirect,possible".into(),
        // Leaks that count as errors. Blocks still reachable at exit are
        // not leaks: Rust's runtime keeps some (the main thread's info, the
        // stdout buffer) until the process ends.
        "--errors-for-leak-kinds=definite,indirect".into(),
        format!("--error-exitcode={VALGRIND_ERROR_EXIT_CODE}"),
        "--num-callers=40".into(),
        format!("--log-file={}", log.display()),
    ]
}

/// Command-line options of `memcheck`.
#[derive(Debug, PartialEq)]
pub struct Options {
    pub cycles: u64,
}

/// Parses `[--cycles N]`.
pub fn parse_options(arguments: &[&str], default_cycles: u64) -> Result<Options, String> {
    let mut options = Options {
        cycles: default_cycles,
    };
    let mut rest = arguments.iter();
    while let Some(&option) = rest.next() {
        let mut value = || {
            rest.next()
                .copied()
                .ok_or(format!("{option} needs a value"))
        };
        match option {
            "--cycles" => {
                let text = value()?;
                options.cycles = text
                    .replace('_', "")
                    .parse()
                    .ok()
                    .filter(|&cycles| cycles > 0)
                    .ok_or(format!(
                        "--cycles takes a positive whole number, not `{text}`"
                    ))?;
            }
            _ => return Err(format!("unknown option `{option}`")),
        }
    }
    Ok(options)
}

/// The FMI 3.0 archive that goes with the FMI 2.0 `archive`:
/// `$SINGLETRACK_FMU3`, else `<name>-fmi3.fmu` beside it, where `cargo xtask
/// fmu` writes it.
fn fmi3_archive(archive: &Path) -> PathBuf {
    match env::var_os(crate::packaged_fmu::FMU3_VARIABLE) {
        Some(path) => PathBuf::from(path),
        None => {
            let name = archive.file_stem().unwrap_or_default().to_string_lossy();
            archive.with_file_name(format!("{name}-fmi3.fmu"))
        }
    }
}

/// The driver FMU's FMI 2.0 and FMI 3.0 archives that go with the car's
/// `archive`: those the driver's variables name, else beside it.
fn driver_archives(archive: &Path) -> [PathBuf; 2] {
    let driver = &crate::fmus::DRIVER;
    [
        (
            driver.fmi2_variable,
            format!("{}.fmu", driver.model_identifier),
        ),
        (
            driver.fmi3_variable,
            format!("{}-fmi3.fmu", driver.model_identifier),
        ),
    ]
    .map(|(variable, file)| match env::var_os(variable) {
        Some(path) => PathBuf::from(path),
        None => archive.with_file_name(file),
    })
}

/// Runs the loop for `cycles` cycles on the FMUs of `archive` (and
/// [`fmi3_archive`], and the driver's [`driver_archives`]) under valgrind,
/// prints valgrind's summaries, and fails on any leak or memory error.
/// Returns a one-line account for the test suite's summary.
pub fn run(workspace: &Workspace, archive: &Path, cycles: u64) -> Result<String, String> {
    let valgrind = system_packages::find_valgrind().ok_or(
        "valgrind is not installed: install Debian's `valgrind` package \
         (`cargo xtask test` installs it itself when run as root)",
    )?;
    let archive3 = fmi3_archive(archive);
    let [driver, driver3] = driver_archives(archive);
    for (path, variable) in [
        (archive, "SINGLETRACK_FMU"),
        (archive3.as_path(), "SINGLETRACK_FMU3"),
        (driver.as_path(), crate::fmus::DRIVER.fmi2_variable),
        (driver3.as_path(), crate::fmus::DRIVER.fmi3_variable),
    ] {
        if !path.is_file() {
            return Err(format!(
                "no FMU at {}: run `cargo xtask fmu` first (or set {variable})",
                path.display()
            ));
        }
    }
    let log = workspace.memcheck_log();
    if let Some(folder) = log.parent() {
        fs::create_dir_all(folder).map_err(|e| format!("{}: {e}", folder.display()))?;
    }
    let _ = fs::remove_file(&log);
    let program = build_loop(workspace)?;
    let mut command = Command::new(valgrind);
    command
        .args(valgrind_arguments(&log))
        .arg(program)
        .args(["--cycles", &cycles.to_string(), "--fmu"])
        .arg(archive)
        .arg("--fmu3")
        .arg(&archive3)
        .arg("--driver")
        .arg(&driver)
        .arg("--driver3")
        .arg(&driver3);
    let started = Instant::now();
    let status = process::run_for_status(&mut command)?;
    let elapsed = started.elapsed().as_secs_f64();
    let text = fs::read_to_string(&log).map_err(|e| {
        format!(
            "valgrind wrote no log to {} ({}): {e}",
            log.display(),
            process::describe_status(status)
        )
    })?;
    let summary = Summary::parse(&text).map_err(|error| {
        print_log(&text);
        format!("{}: {error}", log.display())
    })?;
    let problems = summary.problems();
    let failed = !problems.is_empty() || status.code() == Some(VALGRIND_ERROR_EXIT_CODE);
    if failed {
        print_log(&text);
    }
    println!(
        "valgrind's summary of `memcheck-loop --cycles {cycles}` (tests/kit), {elapsed:.1} s (full log: {}):",
        log.display()
    );
    for line in &summary.lines {
        println!("  {line}");
    }
    if !problems.is_empty() {
        return Err(format!(
            "memcheck found {}; the log is above and in {}",
            problems.join(", "),
            log.display()
        ));
    }
    if failed {
        return Err(format!(
            "valgrind exited with its error status {VALGRIND_ERROR_EXIT_CODE} although its \
             summaries show no error; see {}",
            log.display()
        ));
    }
    if !status.success() {
        return Err(format!(
            "the loop driver failed under valgrind ({}): its message is above",
            process::describe_status(status)
        ));
    }
    if cycles < LONG_RUN_CYCLES {
        println!("the long run: cargo xtask memcheck --cycles {LONG_RUN_CYCLES}");
    }
    Ok(format!(
        "{cycles} cycles of the car and {} of the driver in {elapsed:.0} s: {} allocations, {} frees, nothing lost, no memory error",
        cycles.div_ceil(10),
        summary.allocations,
        summary.frees
    ))
}

/// Builds the test kit's loop with cargo's dev profile; returns its path.
fn build_loop(workspace: &Workspace) -> Result<PathBuf, String> {
    let mut cargo = workspace.cargo();
    cargo.args(["build", "--package", KIT_PACKAGE, "--bin", LOOP_BINARY]);
    process::run(&mut cargo)?;
    let binary = workspace
        .target_dir()
        .join("debug")
        .join(format!("{LOOP_BINARY}{}", env::consts::EXE_SUFFIX));
    if binary.is_file() {
        Ok(binary)
    } else {
        Err(format!(
            "cargo built {KIT_PACKAGE}'s {LOOP_BINARY}, but it is not at {}",
            binary.display()
        ))
    }
}

/// Prints the log without valgrind's `==pid==` prefixes.
fn print_log(text: &str) {
    let lines: Vec<&str> = text.lines().map(strip_prefix).collect();
    println!("valgrind's log:");
    for line in lines.iter().take(MAX_LOG_LINES_SHOWN) {
        println!("  {line}");
    }
    if lines.len() > MAX_LOG_LINES_SHOWN {
        println!("  ... ({} more lines)", lines.len() - MAX_LOG_LINES_SHOWN);
    }
}

/// Bytes in blocks, as valgrind counts them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Blocks {
    pub bytes: u64,
    pub blocks: u64,
}

/// The HEAP SUMMARY, LEAK SUMMARY and ERROR SUMMARY of a memcheck log.
#[derive(Debug, Default, PartialEq, Eq)]
pub struct Summary {
    pub in_use_at_exit: Blocks,
    pub allocations: u64,
    pub frees: u64,
    pub bytes_allocated: u64,
    pub definitely_lost: Blocks,
    pub indirectly_lost: Blocks,
    pub possibly_lost: Blocks,
    pub still_reachable: Blocks,
    pub suppressed: Blocks,
    /// Memory errors, plus the leaks of `--errors-for-leak-kinds`.
    pub errors: u64,
    pub error_contexts: u64,
    pub suppressed_errors: u64,
    /// The summary lines as valgrind wrote them, without the `==pid==` prefix.
    pub lines: Vec<String>,
}

impl Summary {
    /// Reads the summaries from the text of a memcheck log; fails if one is
    /// missing, which means valgrind did not get to the end.
    pub fn parse(log: &str) -> Result<Summary, String> {
        let mut summary = Summary::default();
        let (mut heap, mut leaks, mut errors) = (false, false, false);
        for line in log.lines().map(strip_prefix).map(str::trim) {
            let numbers = numbers_in(line);
            let blocks = || match numbers[..] {
                [bytes, blocks] => Ok(Blocks { bytes, blocks }),
                _ => Err(format!("cannot read `{line}`")),
            };
            let kept = if line.starts_with("in use at exit:") {
                summary.in_use_at_exit = blocks()?;
                true
            } else if line.starts_with("total heap usage:") {
                let [allocations, frees, bytes] = numbers[..] else {
                    return Err(format!("cannot read `{line}`"));
                };
                (summary.allocations, summary.frees, summary.bytes_allocated) =
                    (allocations, frees, bytes);
                heap = true;
                true
            } else if line == "LEAK SUMMARY:" {
                leaks = true;
                true
            } else if line.starts_with("All heap blocks were freed") {
                // Nothing is left, so the LEAK SUMMARY is left out.
                leaks = true;
                true
            } else if line.starts_with("definitely lost:") {
                summary.definitely_lost = blocks()?;
                true
            } else if line.starts_with("indirectly lost:") {
                summary.indirectly_lost = blocks()?;
                true
            } else if line.starts_with("possibly lost:") {
                summary.possibly_lost = blocks()?;
                true
            } else if line.starts_with("still reachable:") {
                summary.still_reachable = blocks()?;
                true
            } else if line.starts_with("suppressed:") {
                summary.suppressed = blocks()?;
                true
            } else if line.starts_with("ERROR SUMMARY:") {
                // `-v` prints it twice; the last one counts.
                let [errors_found, contexts, suppressed, ..] = numbers[..] else {
                    return Err(format!("cannot read `{line}`"));
                };
                (
                    summary.errors,
                    summary.error_contexts,
                    summary.suppressed_errors,
                ) = (errors_found, contexts, suppressed);
                errors = true;
                true
            } else {
                line == "HEAP SUMMARY:"
            };
            if kept {
                summary.lines.push(line.to_string());
            }
        }
        let missing: Vec<&str> = [
            (heap, "HEAP SUMMARY"),
            (leaks, "LEAK SUMMARY"),
            (errors, "ERROR SUMMARY"),
        ]
        .into_iter()
        .filter(|(found, _)| !found)
        .map(|(_, name)| name)
        .collect();
        if missing.is_empty() {
            Ok(summary)
        } else {
            Err(format!(
                "valgrind's log has no {}: valgrind did not finish",
                missing.join(", no ")
            ))
        }
    }

    /// What fails the check: memory errors and memory definitely or
    /// indirectly lost. Possibly lost blocks are listed in the log but do not
    /// fail it, and neither do blocks still reachable at exit.
    pub fn problems(&self) -> Vec<String> {
        let mut problems = Vec::new();
        if self.errors > 0 {
            problems.push(format!(
                "{} from {} (memory errors and leaks)",
                plural(self.errors, "error"),
                plural(self.error_contexts, "context")
            ));
        }
        for (kind, lost) in [
            ("definitely", self.definitely_lost),
            ("indirectly", self.indirectly_lost),
        ] {
            if lost != Blocks::default() {
                problems.push(format!(
                    "{} {kind} lost in {}",
                    plural(lost.bytes, "byte"),
                    plural(lost.blocks, "block")
                ));
            }
        }
        problems
    }
}

/// "1 block", "2 blocks".
fn plural(n: u64, thing: &str) -> String {
    if n == 1 {
        format!("{n} {thing}")
    } else {
        format!("{n} {thing}s")
    }
}

/// A log line without valgrind's `==1234== ` (or `--1234-- `) prefix.
fn strip_prefix(line: &str) -> &str {
    for marker in ["==", "--"] {
        if let Some(rest) = line.strip_prefix(marker)
            && let Some((pid, text)) = rest.split_once(marker)
            && !pid.is_empty()
            && pid.bytes().all(|b| b.is_ascii_digit())
        {
            return text.strip_prefix(' ').unwrap_or(text);
        }
    }
    line
}

/// The numbers in `text`, with valgrind's thousands separators: "1,234 bytes
/// in 5 blocks" gives 1234 and 5.
fn numbers_in(text: &str) -> Vec<u64> {
    text.split(|c: char| !(c.is_ascii_digit() || c == ','))
        .map(|token| token.replace(',', ""))
        .filter(|token| !token.is_empty())
        .filter_map(|token| token.parse().ok())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The end of a clean run of a Rust program (valgrind 3.19).
    const CLEAN: &str = "\
==4242== Memcheck, a memory error detector
==4242== Copyright (C) 2002-2022, and GNU GPL'd, by Julian Seward et al.
==4242== Command: target/debug/memcheck-loop --cycles 2
==4242== 
==4242== 
==4242== HEAP SUMMARY:
==4242==     in use at exit: 1,696 bytes in 7 blocks
==4242==   total heap usage: 12,345 allocs, 12,338 frees, 2,101,234 bytes allocated
==4242== 
==4242== LEAK SUMMARY:
==4242==    definitely lost: 0 bytes in 0 blocks
==4242==    indirectly lost: 0 bytes in 0 blocks
==4242==      possibly lost: 0 bytes in 0 blocks
==4242==    still reachable: 1,696 bytes in 7 blocks
==4242==         suppressed: 0 bytes in 0 blocks
==4242== Reachable blocks (those to which a pointer was found) are not shown.
==4242== To see them, rerun with: --leak-check=full --show-leak-kinds=all
==4242== 
==4242== For lists of detected and suppressed errors, rerun with: -s
==4242== ERROR SUMMARY: 0 errors from 0 contexts (suppressed: 0 from 0)
";

    /// A run that leaked a 24-byte block per cycle, with its loss record.
    const LEAKED: &str = "\
==77== HEAP SUMMARY:
==77==     in use at exit: 4,496 bytes in 107 blocks
==77==   total heap usage: 9,000 allocs, 8,893 frees, 800,000 bytes allocated
==77== 
==77== 2,400 bytes in 100 blocks are definitely lost in loss record 7 of 7
==77==    at 0x4840808: malloc (in /usr/libexec/valgrind/vgpreload_memcheck-amd64-linux.so)
==77==    by 0x1A2B3C: fmu_test_kit::scenario::Scenario::one_cycle (scenario.rs:440)
==77== 
==77== LEAK SUMMARY:
==77==    definitely lost: 2,400 bytes in 100 blocks
==77==    indirectly lost: 300 bytes in 3 blocks
==77==      possibly lost: 0 bytes in 0 blocks
==77==    still reachable: 1,796 bytes in 4 blocks
==77==         suppressed: 0 bytes in 0 blocks
==77== 
==77== ERROR SUMMARY: 2 errors from 2 contexts (suppressed: 0 from 0)
";

    #[test]
    fn a_clean_run_gives_its_numbers_and_no_problem() {
        let summary = Summary::parse(CLEAN).expect("a complete log");
        assert_eq!(
            summary.in_use_at_exit,
            Blocks {
                bytes: 1696,
                blocks: 7
            }
        );
        assert_eq!(
            (summary.allocations, summary.frees, summary.bytes_allocated),
            (12_345, 12_338, 2_101_234)
        );
        assert_eq!(summary.definitely_lost, Blocks::default());
        assert_eq!(summary.indirectly_lost, Blocks::default());
        assert_eq!(
            summary.still_reachable,
            Blocks {
                bytes: 1696,
                blocks: 7
            }
        );
        assert_eq!(
            (
                summary.errors,
                summary.error_contexts,
                summary.suppressed_errors
            ),
            (0, 0, 0)
        );
        assert_eq!(summary.problems(), Vec::<String>::new());
    }

    #[test]
    fn the_summary_lines_are_kept_without_the_process_prefix() {
        let summary = Summary::parse(CLEAN).expect("a complete log");
        assert_eq!(
            summary.lines,
            [
                "HEAP SUMMARY:",
                "in use at exit: 1,696 bytes in 7 blocks",
                "total heap usage: 12,345 allocs, 12,338 frees, 2,101,234 bytes allocated",
                "LEAK SUMMARY:",
                "definitely lost: 0 bytes in 0 blocks",
                "indirectly lost: 0 bytes in 0 blocks",
                "possibly lost: 0 bytes in 0 blocks",
                "still reachable: 1,696 bytes in 7 blocks",
                "suppressed: 0 bytes in 0 blocks",
                "ERROR SUMMARY: 0 errors from 0 contexts (suppressed: 0 from 0)",
            ]
        );
    }

    #[test]
    fn definite_and_indirect_leaks_are_problems_and_loss_records_are_not_summaries() {
        let summary = Summary::parse(LEAKED).expect("a complete log");
        assert_eq!(
            summary.definitely_lost,
            Blocks {
                bytes: 2400,
                blocks: 100
            }
        );
        assert_eq!(
            summary.indirectly_lost,
            Blocks {
                bytes: 300,
                blocks: 3
            }
        );
        assert_eq!(
            summary.problems(),
            [
                "2 errors from 2 contexts (memory errors and leaks)",
                "2400 bytes definitely lost in 100 blocks",
                "300 bytes indirectly lost in 3 blocks",
            ]
        );
    }

    #[test]
    fn memory_errors_fail_the_check_even_without_leaks() {
        let log = CLEAN.replace(
            "ERROR SUMMARY: 0 errors from 0 contexts",
            "ERROR SUMMARY: 1,001 errors from 3 contexts",
        );
        let summary = Summary::parse(&log).expect("a complete log");
        assert_eq!((summary.errors, summary.error_contexts), (1001, 3));
        assert_eq!(
            summary.problems(),
            ["1001 errors from 3 contexts (memory errors and leaks)"]
        );
    }

    #[test]
    fn possibly_lost_and_still_reachable_blocks_do_not_fail_the_check() {
        let log = CLEAN.replace(
            "possibly lost: 0 bytes in 0 blocks",
            "possibly lost: 64 bytes in 1 blocks",
        );
        let summary = Summary::parse(&log).expect("a complete log");
        assert_eq!(
            summary.possibly_lost,
            Blocks {
                bytes: 64,
                blocks: 1
            }
        );
        assert_eq!(summary.problems(), Vec::<String>::new());
    }

    #[test]
    fn a_log_whose_heap_was_all_freed_has_no_leak_summary_and_nothing_lost() {
        let log = "\
==9== HEAP SUMMARY:
==9==     in use at exit: 0 bytes in 0 blocks
==9==   total heap usage: 3 allocs, 3 frees, 1,024 bytes allocated
==9== 
==9== All heap blocks were freed -- no leaks are possible
==9== 
==9== ERROR SUMMARY: 0 errors from 0 contexts (suppressed: 0 from 0)
";
        let summary = Summary::parse(log).expect("a complete log");
        assert_eq!((summary.allocations, summary.frees), (3, 3));
        assert_eq!(summary.still_reachable, Blocks::default());
        assert_eq!(summary.problems(), Vec::<String>::new());
    }

    #[test]
    fn with_verbose_output_the_last_error_summary_counts() {
        let log = CLEAN.replace(
            "==4242== HEAP SUMMARY:",
            "==4242== ERROR SUMMARY: 9 errors from 9 contexts (suppressed: 0 from 0)\n\
             ==4242== HEAP SUMMARY:",
        );
        let summary = Summary::parse(&log).expect("a complete log");
        assert_eq!(summary.errors, 0);
    }

    #[test]
    fn a_log_cut_short_is_refused_and_names_what_is_missing() {
        let cut = &CLEAN[..CLEAN.find("==4242== LEAK SUMMARY").expect("present")];
        let error = Summary::parse(cut).expect_err("incomplete");
        assert!(
            error.contains("no LEAK SUMMARY, no ERROR SUMMARY"),
            "{error}"
        );
        let error = Summary::parse("").expect_err("empty");
        assert!(error.contains("no HEAP SUMMARY"), "{error}");
    }

    #[test]
    fn a_summary_line_valgrind_never_writes_is_refused() {
        let log = CLEAN.replace(
            "definitely lost: 0 bytes in 0 blocks",
            "definitely lost: some bytes",
        );
        let error = Summary::parse(&log).expect_err("unreadable");
        assert!(error.contains("definitely lost: some bytes"), "{error}");
    }

    #[test]
    fn prefixes_of_both_kinds_are_stripped_and_other_lines_kept() {
        assert_eq!(strip_prefix("==123== text"), "text");
        assert_eq!(strip_prefix("--123-- WARNING: x"), "WARNING: x");
        assert_eq!(strip_prefix("==123=="), "");
        assert_eq!(strip_prefix("== x == text"), "== x == text");
        assert_eq!(strip_prefix("memcheck-loop: done"), "memcheck-loop: done");
    }

    #[test]
    fn numbers_keep_their_thousands_together() {
        assert_eq!(
            numbers_in("total heap usage: 1,234 allocs, 5 frees, 1,000,000 bytes allocated"),
            [1234, 5, 1_000_000]
        );
    }

    #[test]
    fn options_give_the_cycles_and_refuse_anything_else() {
        assert_eq!(parse_options(&[], 200), Ok(Options { cycles: 200 }));
        assert_eq!(
            parse_options(&["--cycles", "100_000"], 200),
            Ok(Options { cycles: 100_000 })
        );
        for refused in [
            &["--fmu", "a.fmu"][..],
            &["--cycles"],
            &["--cycles", "0"],
            &["--cycles", "-1"],
            &["--cycles", "many"],
            &["--leak-check"],
        ] {
            assert!(parse_options(refused, 200).is_err(), "{refused:?}");
        }
    }
}
