//! The `uav-planner plan` command: JSON out for a scenario, one-line field errors and exit
//! code 2 for bad files.
// Drives the service (its router, binary or stores): needs the `service` feature.
#![cfg(feature = "service")]

use std::process::Command;

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_uav-planner"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn scenario(n: u32) -> String {
    format!(
        "{}/examples/scenarios/paper-{n}.json",
        env!("CARGO_MANIFEST_DIR")
    )
}

#[test]
fn a_scenario_file_prints_a_route_with_metrics() {
    for algorithm in ["astar", "grid_astar"] {
        let (code, stdout, _) = run(&["plan", &scenario(1), "--algorithm", algorithm]);
        assert_eq!(code, 0);
        let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        assert_eq!(json["algorithm"], algorithm);
        assert!(json["route"]["waypoints"].as_array().unwrap().len() >= 2);
        assert!(json["metrics"]["min_clearance_m"].as_f64().unwrap() >= 0.0);
    }
}

#[test]
fn a_bad_file_gets_one_line_naming_the_field_and_exit_2() {
    let dir = std::env::temp_dir().join(format!("uav-planner-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(scenario(1)).unwrap();
    let cases = [
        (
            text.replace("\"step_m\": 1000.0", "\"step_m\": \"x\""),
            "vehicle.step_m",
        ),
        (
            text.replace("\"r_min_m\": 4000.0", "\"r_min_m\": 9000.0"),
            "threats[0].r_min_m",
        ),
        (
            text.replace("\"radar_range_m\"", "\"radar_rang_m\""),
            "vehicle.radar_rang_m",
        ),
    ];
    for (i, (body, field)) in cases.iter().enumerate() {
        let path = dir.join(format!("bad-{i}.json"));
        std::fs::write(&path, body).unwrap();
        let (code, _, stderr) = run(&["plan", path.to_str().unwrap()]);
        assert_eq!(code, 2, "{stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
        assert!(stderr.contains(field), "{stderr} does not name {field}");
    }
}
