//! Command-line front end: `uav-planner plan FILE.json` prints a route and its metrics.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use uav_planner::{Algorithm, PlanError, PlanRequest, plan};

#[derive(Parser)]
#[command(
    version,
    about = "Route planning for unmanned aircraft around circular threats"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Plan a static route for a plan request or scenario file and print it as JSON.
    Plan {
        /// A plan request or a scenario file (JSON).
        file: PathBuf,
        /// Planner to run; overrides the file's `algorithm`.
        #[arg(long, value_parser = parse_algorithm)]
        algorithm: Option<Algorithm>,
    },
}

/// Accepts the algorithm names of the request format (`astar`, `grid_astar`).
fn parse_algorithm(name: &str) -> Result<Algorithm, String> {
    serde_json::from_value(serde_json::Value::String(name.to_owned()))
        .map_err(|_| format!("unknown algorithm `{name}` (expected astar or grid_astar)"))
}

/// Exit code for unreadable, malformed or invalid input.
const EXIT_BAD_INPUT: u8 = 2;
/// Exit code for a valid request that has no route.
const EXIT_NO_ROUTE: u8 = 1;

fn read_request(file: &PathBuf) -> Result<PlanRequest, String> {
    let text = std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let field = e.path().to_string();
        format!("{}: field `{field}`: {}", file.display(), e.into_inner())
    })
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let Command::Plan { file, algorithm } = cli.command;
    let mut request = match read_request(&file) {
        Ok(r) => r,
        Err(message) => {
            eprintln!("error: {message}");
            return ExitCode::from(EXIT_BAD_INPUT);
        }
    };
    if let Some(a) = algorithm {
        request.algorithm = a;
    }
    match plan(&request) {
        Ok(p) => {
            println!(
                "{}",
                serde_json::to_string_pretty(&p).expect("plans serialize")
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {} ({e})", e.code());
            let validation = matches!(
                e,
                PlanError::InvalidInput { .. }
                    | PlanError::OutOfBounds { .. }
                    | PlanError::StartInThreat { .. }
                    | PlanError::GoalInThreat { .. }
            );
            ExitCode::from(if validation {
                EXIT_BAD_INPUT
            } else {
                EXIT_NO_ROUTE
            })
        }
    }
}
