//! Running external programs, echoing each command line first and turning a
//! failure into a message that names the command.

use std::fs::File;
use std::io::Write;
use std::path::Path;
use std::process::{Command, ExitStatus, Output, Stdio};

/// Runs `command` with the terminal as its stdin, stdout and stderr, and
/// fails unless it exits successfully.
pub fn run(command: &mut Command) -> Result<(), String> {
    let status = run_for_status(command)?;
    if status.success() {
        Ok(())
    } else {
        Err(format!(
            "`{}` {}",
            command_line(command),
            describe_status(status)
        ))
    }
}

/// Runs `command` like [`run`] but hands back its exit status, for callers
/// that give some codes a meaning of their own.
pub fn run_for_status(command: &mut Command) -> Result<ExitStatus, String> {
    println!("$ {}", command_line(command));
    command
        .status()
        .map_err(|error| could_not_start(command, &error))
}

/// Runs `command` with its stdout and stderr going to the file `log`, for a
/// step that runs beside others whose output is on the terminal; the command
/// line is the log's first line.
pub fn run_into_log(command: &mut Command, log: &Path) -> Result<ExitStatus, String> {
    let mut file = File::create(log)
        .map_err(|error| format!("could not create {}: {error}", log.display()))?;
    writeln!(file, "$ {}", command_line(command))
        .and_then(|()| file.try_clone())
        .map(|errors| command.stdout(file).stderr(errors))
        .map_err(|error| format!("could not write {}: {error}", log.display()))?;
    command
        .status()
        .map_err(|error| could_not_start(command, &error))
}

/// Runs `command` quietly and captures what it prints, for probes whose
/// output is parsed rather than shown.
pub fn capture(command: &mut Command) -> Result<Output, String> {
    command
        .stdin(Stdio::null())
        .output()
        .map_err(|error| could_not_start(command, &error))
}

/// Runs `command` quietly and hands back its stdout, for programs whose
/// output is parsed; an error with the command line, how it ended and its
/// stderr if it failed.
pub fn capture_stdout(command: &mut Command) -> Result<String, String> {
    let output = capture(command)?;
    if !output.status.success() {
        return Err(format!(
            "`{}` {}:\n{}",
            command_line(command),
            describe_status(output.status),
            String::from_utf8_lossy(&output.stderr)
        ));
    }
    Ok(String::from_utf8_lossy(&output.stdout).into_owned())
}

/// The command as a user would type it (without quoting: for messages only).
pub fn command_line(command: &Command) -> String {
    let program = command.get_program().to_string_lossy();
    let arguments = command
        .get_args()
        .map(|argument| argument.to_string_lossy());
    std::iter::once(program)
        .chain(arguments)
        .collect::<Vec<_>>()
        .join(" ")
}

/// "exited with status 101", or the signal that killed it.
pub fn describe_status(status: ExitStatus) -> String {
    match status.code() {
        Some(code) => format!("exited with status {code}"),
        None => format!("was terminated ({status})"),
    }
}

fn could_not_start(command: &Command, error: &std::io::Error) -> String {
    format!(
        "could not start `{}`: {error}",
        command.get_program().to_string_lossy()
    )
}
