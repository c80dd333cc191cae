//! The `gyrofree` command line (FORMATS.md): `demo`, `simulate`, `reconstruct`, `compare`,
//! `check`, `metrics`, `batch`, `calibrate`, `report`, `filter`, `field`, `export`.
//!
//! `main` owns the exit codes and nothing else: 0 success, 2 bad input or usage (one line on
//! stderr, the library's message, which names the file), 1 internal failure. The flags live in
//! [`cli`], one module per command in [`commands`].

mod cli;
mod commands;
mod error;
mod stdout;

use clap::Parser;
use cli::{Cli, Command};
use error::CliError;
use std::process::ExitCode;
use stdout::Stdout;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => return usage_error(&e),
    };
    install_signal_cleanup();
    let mut out = Stdout::new();
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run(cli, &mut out)));
    match result {
        Ok(Ok(())) => match out.finish() {
            Ok(()) => ExitCode::SUCCESS,
            // A closed pipe (`gyrofree metrics k.csv | head`) is how a reader says it has
            // enough: end quietly, as ripgrep does.
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("gyrofree: cannot write to standard output: {e}");
                ExitCode::from(1)
            }
        },
        Ok(Err(CliError::File(gyrofree_io::Error::Io { path, kind, .. })))
            if kind == std::io::ErrorKind::BrokenPipe && path.as_os_str() == "-" =>
        {
            ExitCode::SUCCESS
        }
        Ok(Err(e)) => {
            eprintln!("gyrofree: {e}");
            ExitCode::from(2)
        }
        Err(_) => {
            eprintln!(
                "gyrofree: internal error (please report it with the command and input files)"
            );
            ExitCode::from(1)
        }
    }
}

/// One clear line on stderr for a usage error (exit 2); help and version on stdout (exit 0).
fn usage_error(e: &clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        ErrorKind::MissingSubcommand | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            use clap::CommandFactory;
            let names: Vec<String> = Cli::command()
                .get_subcommands()
                .map(|c| c.get_name().to_owned())
                .filter(|n| n != "help")
                .collect();
            eprintln!(
                "gyrofree: a subcommand is needed: {} (gyrofree --help for more)",
                names.join(", ")
            );
            return ExitCode::from(2);
        }
        _ => {}
    }
    // One clear line: clap's message up to its usage section, joined.
    let text = e.render().to_string();
    let parts: Vec<&str> = text
        .lines()
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    let line = parts.join(" ");
    eprintln!("gyrofree: {}", line.trim_start_matches("error: "));
    ExitCode::from(2)
}

/// On SIGINT or SIGTERM: remove the temporary files of outputs being written and exit with
/// 128 + the signal number (130, 143), leaving every previous output as it was.
fn install_signal_cleanup() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) {
        // A thread that cannot be started (a process limit) leaves the default handlers.
        let _ = std::thread::Builder::new().spawn(move || {
            if let Some(sig) = signals.forever().next() {
                gyrofree_io::remove_temporaries();
                std::process::exit(128 + sig);
            }
        });
    }
}

fn run(cli: Cli, out: &mut Stdout) -> commands::Result {
    match cli.command {
        Command::Demo(a) => commands::demo::run(&a, out),
        Command::Simulate(a) => commands::simulate::run(&a),
        Command::Reconstruct(a) => commands::reconstruct::run(&a),
        Command::Compare(a) => commands::compare::run(&a, out),
        Command::Check(a) => commands::check::run(&a, out),
        Command::Metrics(a) => commands::metrics::run(&a, out),
        Command::Field(a) => commands::field::run(&a),
        Command::Design(a) => commands::design::run(&a, out),
        Command::Filter(a) => commands::filter::run(&a),
        Command::Report(a) => commands::report::run(&a),
        Command::Batch(a) => commands::batch::run(&a),
        Command::Calibrate(a) => commands::calibrate::run(&a, out),
        Command::Export(a) => commands::export::run(&a),
    }
}
