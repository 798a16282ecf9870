//! How the hybrid detours at each vehicle scale: for every (step, R_min) setting of
//! `tests/scales`, simulates generated missions and prints a Markdown table of detours by
//! method, missions reaching the goal and the extra length flown over the static route.
//! `cargo run --release --example detour_scales [missions per setting]`

#[path = "../tests/scales/mod.rs"]
mod scales;

use std::collections::BTreeMap;
use std::time::Instant;
use uav_planner::dynamic::mission::{MissionEvent, MissionOutcome};
use uav_planner::model::path::path_length;
use uav_planner::simulate;

fn main() {
    let count: usize = std::env::args()
        .nth(1)
        .map_or(40, |n| n.parse().expect("a count of missions"));
    println!(
        "| step_m / R_min | missions | detours by method | field failures | reach goal | extra length (median, max) | ms per mission |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (step, r_min) in scales::SETTINGS {
        let began = Instant::now();
        let mut methods: BTreeMap<String, usize> = BTreeMap::new();
        let mut failures: BTreeMap<String, usize> = BTreeMap::new();
        let mut reached = 0;
        let mut extra = Vec::new();
        let missions = scales::sample(step, r_min, count);
        for mission in &missions {
            let Ok(report) = simulate(mission) else {
                *methods.entry("refused".into()).or_default() += 1;
                continue;
            };
            for event in &report.events {
                if let MissionEvent::Detour { detour } = event {
                    let method = serde_json::to_value(detour.method).unwrap();
                    *methods
                        .entry(method.as_str().unwrap().to_owned())
                        .or_default() += 1;
                    if let Some(failure) = detour.field_failure {
                        *failures.entry(failure.code().to_owned()).or_default() += 1;
                    }
                }
            }
            if report.outcome == MissionOutcome::ReachesGoal {
                reached += 1;
                let planned = report
                    .static_route
                    .as_ref()
                    .map_or(f64::NAN, |r| path_length(&r.path));
                extra.push(report.metrics.length_m / planned - 1.0);
            }
        }
        extra.sort_by(f64::total_cmp);
        let median = extra.get(extra.len() / 2).copied().unwrap_or(f64::NAN);
        let max = extra.last().copied().unwrap_or(f64::NAN);
        let tally = |m: &BTreeMap<String, usize>| {
            m.iter()
                .map(|(k, v)| format!("{k} {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        #[allow(clippy::cast_precision_loss)]
        let ms = began.elapsed().as_secs_f64() * 1000.0 / count as f64;
        println!(
            "| {step} / {r_min} | {count} | {} | {} | {reached} | {:.1}%, {:.1}% | {ms:.0} |",
            tally(&methods),
            tally(&failures),
            100.0 * median,
            100.0 * max,
        );
    }
}
