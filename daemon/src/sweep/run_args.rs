//! The `lscd run` arguments a sweep passes to its runs (after `--`), checked once before the
//! sweep starts with the parser `lscd run` itself uses, so a bad one is refused up front (exit
//! status 2, naming the argument, the value and what is allowed) rather than failing every run.

use crate::error::CommandError;
use crate::run::RunArgs;
use clap::error::{ContextKind, ContextValue, ErrorKind};
use std::error::Error as _;

/// `lscd run`'s command line without the program name.
#[derive(clap::Parser, Debug)]
#[command(no_binary_name = true, disable_help_flag = true)]
struct RunLine {
    #[command(flatten)]
    run: RunArgs,
}

/// Options a sweep sets itself for every run, with why a run may not set them.
const SET_BY_THE_SWEEP: &[(&str, &str)] = &[
    ("--scene", "the sweep gives each run its planned scene"),
    ("--preset", "the sweep gives each run its planned scene"),
    (
        "--resume",
        "the sweep resumes an interrupted run from its own checkpoint",
    ),
    ("--name", "each run is named after its scene"),
    ("--record", "the sweep writes <run>/recording.mcap"),
    ("--checkpoint", "the sweep writes <run>/checkpoint.json"),
    ("--fields-out", "the sweep writes <run>/fields.json"),
    ("--final-state", "the sweep writes <run>/final.json"),
    ("--settled-state", "the sweep writes <run>/settled.json"),
    ("--threads", "use the sweep's --threads"),
    ("--checkpoint-every", "use the sweep's --checkpoint-every"),
    (
        "--dump-scene",
        "it prints the scene and runs nothing (`lscd run --dump-scene`)",
    ),
    (
        "--linger",
        "a lingering run never ends, so the sweep would never go on",
    ),
    (
        "--paused",
        "a paused run waits for an operator, so the sweep would never go on",
    ),
];

/// Which of [`SET_BY_THE_SWEEP`] `run` sets.
fn set_by_the_sweep(run: &RunArgs) -> Vec<&'static str> {
    // One entry per flag of SET_BY_THE_SWEEP, in its order (the type makes the count agree).
    let given: [bool; SET_BY_THE_SWEEP.len()] = [
        run.scene.is_some(),
        run.preset.is_some(),
        run.resume.is_some(),
        run.name.is_some(),
        run.record.is_some(),
        run.checkpoint.is_some(),
        run.fields_out.is_some(),
        run.final_state.is_some(),
        run.settled_state.is_some(),
        run.threads.is_some(),
        run.checkpoint_every.is_some(),
        run.dump_scene,
        run.linger,
        run.paused,
    ];
    SET_BY_THE_SWEEP
        .iter()
        .zip(given)
        .filter(|(_, given)| *given)
        .map(|((flag, _), _)| *flag)
        .collect()
}

/// The message of a clap error about `lscd run`'s arguments: `--flag = value: allowed …` for a
/// value a shared parser refused (as `lscd` prints it), clap's own first line otherwise.
fn clap_message(e: &clap::Error) -> String {
    if e.kind() == ErrorKind::ValueValidation
        && let (Some(ContextValue::String(arg)), Some(ContextValue::String(value))) = (
            e.get(ContextKind::InvalidArg),
            e.get(ContextKind::InvalidValue),
        )
        && let Some(reason) = e.source()
    {
        let flag = arg.split_whitespace().next().unwrap_or(arg);
        return format!("{flag} = {value}: {reason}");
    }
    let text = e.render().to_string();
    let first = text.lines().next().unwrap_or_default();
    first.strip_prefix("error: ").unwrap_or(first).to_string()
}

fn parse(line: &[String]) -> Result<RunArgs, String> {
    use clap::Parser;
    RunLine::try_parse_from(line)
        .map(|l| l.run)
        .map_err(|e| clap_message(&e))
}

/// Check the sweep's run arguments `run_args`: `lscd run` must accept them, and they may not
/// set what the sweep sets itself. `fresh_attempt` is the whole `lscd run` line (without `run`)
/// of a run's first attempt, sweep's options and `run_args` together, so that conflicts between
/// them are found too.
pub fn check_run_args(run_args: &[String], fresh_attempt: &[String]) -> Result<(), CommandError> {
    let refused = |why: String| {
        CommandError::bad_input(format!(
            "run arguments (after --) {}: {why}",
            run_args.join(" ")
        ))
    };
    let run = parse(run_args).map_err(|e| refused(format!("{e} (as `lscd run` reads them)")))?;
    let taken = set_by_the_sweep(&run);
    if let Some(flag) = taken.first() {
        let why = SET_BY_THE_SWEEP
            .iter()
            .find(|(f, _)| f == flag)
            .map_or("", |(_, why)| why);
        let value = run_args
            .iter()
            .position(|a| a == flag || a.starts_with(&format!("{flag}=")))
            .and_then(|i| {
                run_args[i]
                    .split_once('=')
                    .map(|(_, v)| v.to_string())
                    .or_else(|| run_args.get(i + 1).cloned())
            })
            .filter(|v| !v.starts_with("--"))
            .unwrap_or_default();
        let value = if value.is_empty() {
            String::new()
        } else {
            format!(" = {value}")
        };
        return Err(refused(format!(
            "{flag}{value}: the sweep sets it itself ({why}); allowed any other `lscd run` option but {}",
            SET_BY_THE_SWEEP
                .iter()
                .map(|(f, _)| *f)
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    parse(fresh_attempt).map_err(|e| refused(format!("{e} (with the options the sweep sets)")))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(args: &[&str]) -> Vec<String> {
        args.iter().map(|s| s.to_string()).collect()
    }

    fn check(args: &[&str]) -> Result<(), String> {
        let run_args = strings(args);
        let mut line = strings(&["--scene", "s.toml", "--name", "x", "--threads", "1"]);
        line.extend(run_args.iter().cloned());
        check_run_args(&run_args, &line).map_err(|e| {
            assert!(matches!(e, CommandError::BadInput(_)), "{e}");
            e.to_string()
        })
    }

    #[test]
    fn good_run_arguments_pass() {
        assert_eq!(check(&[]), Ok(()));
        assert_eq!(check(&["--until", "0.5", "--average-from", "auto"]), Ok(()));
        assert_eq!(check(&["--headless", "--until=2"]), Ok(()));
    }

    #[test]
    fn bad_values_name_the_argument_the_value_and_what_is_allowed() {
        let e = check(&["--until", "nan"]).unwrap_err();
        assert!(e.contains("--until = nan: allowed 0 to 1e6 seconds"), "{e}");
        let e = check(&["--sample-every", "0"]).unwrap_err();
        assert!(
            e.contains("--sample-every = 0: allowed an integer >= 1"),
            "{e}"
        );
        let e = check(&["--no-such-option"]).unwrap_err();
        assert!(e.contains("--no-such-option"), "{e}");
    }

    #[test]
    fn what_the_sweep_sets_itself_is_refused_saying_so() {
        for (args, flag) in [
            (vec!["--resume", "/etc/passwd"], "--resume = /etc/passwd"),
            (vec!["--name", "../../x"], "--name = ../../x"),
            (vec!["--record=r.mcap"], "--record = r.mcap"),
            (vec!["--fields-out", "f.json"], "--fields-out = f.json"),
            (
                vec!["--settled-state", "s.json"],
                "--settled-state = s.json",
            ),
            (vec!["--threads", "4"], "--threads = 4"),
            (vec!["--linger"], "--linger"),
        ] {
            let e = check(&args).unwrap_err();
            assert!(e.contains(flag), "{args:?}: {e}");
            assert!(e.contains("the sweep sets it itself"), "{args:?}: {e}");
        }
    }
}
