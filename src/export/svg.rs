//! SVG figures of a simulated mission in the style of the paper's Fig. 7-10: bounds, the
//! operating area and no-fly zones, lethal and exposure circles (unknown threats dashed),
//! static and flown routes, numbered detour entry and exit points, start and goal, and the
//! pure APF run with where it failed; a moving threat's track, and its lethal circle where it
//! was when sensed and at its closest approach.

use crate::dynamic::mission::{MissionEvent, MissionOutcome, MissionReport};
use crate::error::PlanError;
use crate::export::formats::{ARC_STEP, timed_points};
use crate::model::geometry::Point;
use crate::model::path::densified;
use crate::model::world::{Detection, NoFlyZone, Threat};
use crate::request::mission::{Mission, MissionScenario};
use crate::search::problem::Algorithm;
use std::fmt::Write;

/// Drawing width of the map, pixels.
const MAP_PX: f64 = 760.0;
/// Margin around the map, pixels.
const MARGIN_PX: f64 = 20.0;
/// Height of the legend strip under the map, pixels.
const LEGEND_PX: f64 = 70.0;

struct Canvas {
    min: Point,
    max_y: f64,
    scale: f64,
    out: String,
}

impl Canvas {
    fn x(&self, p: &Point) -> f64 {
        MARGIN_PX + (p.x - self.min.x) * self.scale
    }

    fn y(&self, p: &Point) -> f64 {
        MARGIN_PX + (self.max_y - p.y) * self.scale
    }

    fn circle(&mut self, c: &Point, r: f64, style: &str) {
        let (x, y, r) = (self.x(c), self.y(c), r * self.scale);
        let _ = writeln!(
            self.out,
            r#"<circle cx="{x:.1}" cy="{y:.1}" r="{r:.1}" {style}/>"#
        );
    }

    /// An SVG `points` list of `points`.
    fn points(&self, points: &[Point]) -> String {
        let coords: Vec<String> = points
            .iter()
            .map(|p| format!("{:.1},{:.1}", self.x(p), self.y(p)))
            .collect();
        coords.join(" ")
    }

    fn polygon(&mut self, points: &[Point], style: &str) {
        let points = self.points(points);
        let _ = writeln!(self.out, r#"<polygon points="{points}" {style}/>"#);
    }

    fn polyline(&mut self, points: &[Point], style: &str) {
        let points = self.points(points);
        let _ = writeln!(
            self.out,
            r#"<polyline points="{points}" fill="none" {style}/>"#
        );
    }

    fn label(&mut self, p: &Point, text: &str, style: &str) {
        let (x, y) = (self.x(p) + 6.0, self.y(p) - 6.0);
        let _ = writeln!(
            self.out,
            r#"<text x="{x:.1}" y="{y:.1}" font-family="sans-serif" font-size="12" {style}>{text}</text>"#
        );
    }

    /// A no-fly zone, dashed and paler while unknown.
    fn zone(&mut self, zone: &NoFlyZone, known: bool) {
        let style = if known {
            r##"fill="#b71c1c" fill-opacity="0.35" stroke="#b71c1c""##
        } else {
            r##"fill="#b71c1c" fill-opacity="0.18" stroke="#b71c1c" stroke-dasharray="6 4""##
        };
        self.polygon(&zone.polygon, style);
    }

    fn threat(&mut self, t: &Threat, radar: f64, known: bool) {
        let dash = if known {
            ""
        } else {
            r#" stroke-dasharray="6 4""#
        };
        let opacity = if known { "0.35" } else { "0.18" };
        self.circle(
            &t.center,
            t.exposure_radius(radar),
            &format!(r##"fill="#ffb74d" fill-opacity="{opacity}" stroke="#ef6c00"{dash}"##),
        );
        self.circle(
            &t.center,
            t.lethal_radius(radar),
            &format!(r##"fill="#e53935" fill-opacity="{opacity}" stroke="#b71c1c"{dash}"##),
        );
        self.label(&t.center, &escape(&t.id), r##"fill="#4e342e""##);
    }

    /// A moving threat: where it is at t = 0 (as [`Canvas::threat`]), its track over the
    /// flight, and its lethal circle where it was when it was sensed and at its closest
    /// approach to the flown path (`flown`: points with their times).
    fn moving_threat(
        &mut self,
        t: &Threat,
        radar: f64,
        known: bool,
        flown: &[(Point, f64)],
        sensed_s: Option<f64>,
    ) {
        self.threat(t, radar, known);
        let (Some(&(_, first)), Some(&(_, last))) = (flown.first(), flown.last()) else {
            return;
        };
        self.polyline(
            &[t.center_at(first), t.center_at(last)],
            r##"stroke="#6d4c41" stroke-width="1.5" stroke-dasharray="2 3""##,
        );
        let lethal = t.lethal_radius(radar);
        if let Some(at) = sensed_s {
            let c = t.center_at(at);
            self.circle(
                &c,
                lethal,
                r##"fill="none" stroke="#ef6c00" stroke-width="1.5""##,
            );
            self.label(
                &c,
                &format!("{} sensed {at:.0} s", escape(&t.id)),
                r##"fill="#ef6c00""##,
            );
        }
        let closest = flown
            .iter()
            .filter(|(_, time)| t.motion.active_at(*time))
            .map(|(p, time)| ((p - t.center_at(*time)).norm(), *time))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((distance, at)) = closest {
            let c = t.center_at(at);
            self.circle(
                &c,
                lethal,
                r##"fill="none" stroke="#4e342e" stroke-width="1.5""##,
            );
            self.label(
                &c,
                &format!(
                    "{} closest {:.0} m at {at:.0} s",
                    escape(&t.id),
                    distance - lethal
                ),
                r##"fill="#4e342e""##,
            );
        }
    }
}

impl Canvas {
    /// The mission's threats, known and unknown, moving ones with their tracks and where
    /// they were when sensed and at their closest approach to the flown path.
    fn threats(&mut self, mission: &MissionScenario, report: &MissionReport) {
        let radar = mission.scenario.local.vehicle.radar_range_m;
        let flown = timed_points(
            &densified(&report.flown_route.path, ARC_STEP),
            report.flown_route.eta_s.first().copied().unwrap_or(0.0),
            mission.scenario.local.vehicle.speed_mps,
        );
        let sensed = |id: &str| {
            report.events.iter().find_map(|e| match e {
                MissionEvent::ThreatSensed {
                    threat_id, time_s, ..
                } if threat_id == id => Some(*time_s),
                _ => None,
            })
        };
        let known = mission.scenario.local.threats.iter().map(|t| (t, true));
        let unknown = mission.unknown_threats.iter().filter_map(|d| match d {
            Detection::Threat(t) => Some((t, false)),
            Detection::Zone(_) => None,
        });
        for (t, known) in known.chain(unknown) {
            if t.motion.is_static() {
                self.threat(t, radar, known);
            } else {
                self.moving_threat(t, radar, known, &flown, sensed(&t.id));
            }
        }
    }
}

impl Canvas {
    fn legend(&mut self, top: f64, outcome: &str) {
        let flown = format!("flown (hybrid): {outcome}");
        let items = [
            ("#1565c0", "static route (improved A*)"),
            ("#2e7d32", flown.as_str()),
            ("#8e24aa", "pure APF"),
            ("#b71c1c", "lethal / exposure; dashed: unknown"),
        ];
        for (i, (colour, text)) in items.iter().enumerate() {
            #[allow(clippy::cast_precision_loss)]
            let x = MARGIN_PX + (i % 2) as f64 * 380.0;
            #[allow(clippy::cast_precision_loss)]
            let y = top + (i / 2) as f64 * 22.0;
            let _ = writeln!(
                self.out,
                r#"<line x1="{x:.0}" y1="{y:.0}" x2="{:.0}" y2="{y:.0}" stroke="{colour}" stroke-width="3"/><text x="{:.0}" y="{:.0}" font-family="sans-serif" font-size="13">{}</text>"#,
                x + 28.0,
                x + 34.0,
                y + 4.0,
                escape(text)
            );
        }
    }
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Draws the hybrid's `report` for `mission` (both on the local plane), with the pure APF
/// run `apf` for comparison and `caption` in the legend.
#[must_use]
pub fn render(
    mission: &MissionScenario,
    report: &MissionReport,
    apf: Option<&MissionReport>,
    caption: &str,
) -> String {
    let bounds = mission.scenario.local.bounds;
    let (width, height) = bounds.size();
    let scale = MAP_PX / width.max(height);
    let mut c = Canvas {
        min: bounds.min,
        max_y: bounds.max.y,
        scale,
        out: String::new(),
    };
    let (w_px, h_px) = (width * scale, height * scale);
    let total_w = w_px + 2.0 * MARGIN_PX;
    let total_h = h_px + 2.0 * MARGIN_PX + LEGEND_PX;
    let _ = writeln!(
        c.out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{total_w:.0}" height="{total_h:.0}" viewBox="0 0 {total_w:.0} {total_h:.0}">"#
    );
    let _ = writeln!(
        c.out,
        r##"<rect x="{MARGIN_PX}" y="{MARGIN_PX}" width="{w_px:.1}" height="{h_px:.1}" fill="#fafafa" stroke="#333"/>"##
    );
    if let Some(area) = &mission.scenario.local.operating_area {
        c.polygon(
            area,
            r##"fill="none" stroke="#2e7d32" stroke-width="1.5" stroke-dasharray="10 4""##,
        );
    }
    for zone in &mission.scenario.local.no_fly_zones {
        c.zone(zone, true);
    }
    c.threats(mission, report);
    for detection in &mission.unknown_threats {
        if let Detection::Zone(z) = detection {
            c.zone(z, false);
        }
    }
    if let Some(route) = &report.static_route {
        c.polyline(
            &densified(&route.path, ARC_STEP),
            r##"stroke="#1565c0" stroke-width="2" stroke-dasharray="8 5""##,
        );
    }
    if let Some(apf) = apf {
        let trajectory = &densified(&apf.flown_route.path, ARC_STEP);
        c.polyline(trajectory, r##"stroke="#8e24aa" stroke-width="1.5""##);
        if apf.outcome != MissionOutcome::ReachesGoal
            && let Some(end) = trajectory.last()
        {
            c.circle(
                end,
                4.0 / scale,
                r##"fill="none" stroke="#8e24aa" stroke-width="2""##,
            );
            c.label(end, &format!("APF: {}", apf.outcome), r##"fill="#8e24aa""##);
        }
    }
    c.polyline(
        &densified(&report.flown_route.path, ARC_STEP),
        r##"stroke="#2e7d32" stroke-width="2.5""##,
    );
    let mut n = 0;
    for event in &report.events {
        if let MissionEvent::Detour { detour } = event {
            n += 1;
            let (entry, exit) = (&detour.entry, &detour.exit);
            c.circle(entry, 4.0 / scale, r##"fill="#2e7d32""##);
            c.label(
                entry,
                &format!("A{n}"),
                r##"fill="#1b5e20" font-weight="bold""##,
            );
            c.circle(
                exit,
                4.0 / scale,
                r##"fill="#fff" stroke="#2e7d32" stroke-width="2""##,
            );
            c.label(
                exit,
                &format!("B{n}"),
                r##"fill="#1b5e20" font-weight="bold""##,
            );
        }
    }
    c.circle(
        &mission.scenario.local.start,
        6.0 / scale,
        r##"fill="#000""##,
    );
    c.label(&mission.scenario.local.start, "start", r##"fill="#000""##);
    c.circle(
        &mission.scenario.local.goal,
        6.0 / scale,
        r##"fill="#fdd835" stroke="#000""##,
    );
    c.label(&mission.scenario.local.goal, "goal", r##"fill="#000""##);
    c.legend(h_px + 2.0 * MARGIN_PX + 16.0, caption);
    c.out.push_str("</svg>\n");
    c.out
}

/// Simulates `mission` (in any frame) with its algorithm and with the pure APF, and draws
/// both: the CLI's and the service's figure. Returns the first's report, in the mission's
/// frame, and the drawing.
///
/// # Errors
/// As [`crate::request::mission::simulate`].
pub fn simulated_figure(mission: &Mission) -> Result<(MissionReport, String), PlanError> {
    let made = mission.scenario()?;
    let report = made.simulate_local()?;
    let mut pure = made.clone();
    pure.scenario.local.algorithm = Algorithm::Apf;
    let apf = pure.simulate_local().ok();
    let figure = render(&made, &report, apf.as_ref(), report.outcome.code());
    Ok((made.scenario.answer(Ok(report))?, figure))
}
