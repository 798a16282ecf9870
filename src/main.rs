//! Command-line front end: `uav-planner plan FILE.json` prints a route and its metrics;
//! `uav-planner simulate FILE.json [--svg OUT.svg]` flies a mission and can draw it.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use uav_planner::mission::{Mission, simulate};
use uav_planner::svg::render;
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
    /// Fly a mission (a scenario file) with the hybrid, replanning around unknown threats as
    /// they are sensed, and print the report as JSON.
    Simulate {
        /// A mission or scenario file (JSON).
        file: PathBuf,
        /// Also draw the mission, with the pure APF run for comparison, to this SVG file.
        #[arg(long)]
        svg: Option<PathBuf>,
    },
}

/// Accepts the algorithm names of the request format (`astar`, `grid_astar`, `apf`).
fn parse_algorithm(name: &str) -> Result<Algorithm, String> {
    serde_json::from_value(serde_json::Value::String(name.to_owned()))
        .map_err(|_| format!("unknown algorithm `{name}` (expected astar, grid_astar or apf)"))
}

/// Exit code for unreadable, malformed or invalid input.
const EXIT_BAD_INPUT: u8 = 2;
/// Exit code for a valid request that has no route.
const EXIT_NO_ROUTE: u8 = 1;

fn read_json<T: serde::de::DeserializeOwned>(file: &PathBuf) -> Result<T, String> {
    let text = std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let field = e.path().to_string();
        format!("{}: field `{field}`: {}", file.display(), e.into_inner())
    })
}

/// Refusals caused by the input itself, as opposed to a world with no route.
fn is_bad_input(e: &PlanError) -> bool {
    matches!(
        e,
        PlanError::InvalidInput { .. }
            | PlanError::OutOfBounds { .. }
            | PlanError::StartInThreat { .. }
            | PlanError::GoalInThreat { .. }
    )
}

fn fail(e: &PlanError) -> ExitCode {
    eprintln!("error: {} ({e})", e.code());
    ExitCode::from(if is_bad_input(e) {
        EXIT_BAD_INPUT
    } else {
        EXIT_NO_ROUTE
    })
}

fn main() -> ExitCode {
    match Cli::parse().command {
        Command::Plan { file, algorithm } => {
            let mut request: PlanRequest = match read_json(&file) {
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
                Err(e) => fail(&e),
            }
        }
        Command::Simulate { file, svg } => {
            let mission: Mission = match read_json(&file) {
                Ok(m) => m,
                Err(message) => {
                    eprintln!("error: {message}");
                    return ExitCode::from(EXIT_BAD_INPUT);
                }
            };
            let report = match simulate(&mission) {
                Ok(r) => r,
                Err(e) => return fail(&e),
            };
            println!(
                "{}",
                serde_json::to_string_pretty(&report).expect("reports serialize")
            );
            if let Some(out) = svg {
                let mut pure = mission.clone();
                pure.plan.algorithm = Algorithm::Apf;
                let apf = simulate(&pure).ok();
                if let Err(e) = std::fs::write(&out, render(&mission, &report, apf.as_ref())) {
                    eprintln!("error: {}: {e}", out.display());
                    return ExitCode::from(EXIT_BAD_INPUT);
                }
            }
            ExitCode::SUCCESS
        }
    }
}
