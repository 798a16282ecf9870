//! The paper's improved A*: each pose expands only into its forward sector, `2n + 1` steps of
//! length L at headings ψ + k·φ/n, so every step respects the turn limit. An analytic shot
//! closes on the goal, the tangent-graph heuristic steers around known threats, and the raw
//! path is shortcut and tightened into a short flyable route.

use crate::geometry::{Point, direction, turn_between, unit, wrap_angle};
use crate::planner::Problem;
use crate::search::{Found, SearchFailure, astar};
use crate::smoothing::Smoother;
use crate::tangent::TangentHeuristic;
use crate::world::World;
use std::f64::consts::TAU;

/// Successors on each side of the current heading (`n` in the paper): `2n + 1` per node.
pub const SECTOR_DIVISIONS: i32 = 3;

/// Heuristic inflation for shortest-route searches (`exposure_weight` 0). The lattice path
/// zig-zags around the straight line the heuristic measures, so an exact heuristic would
/// expand a wide band of ties; 0.5% makes the search follow the heuristic while keeping it
/// from preferring a way around the threats that is more than 0.5% longer than the best.
pub const LENGTH_INFLATION: f64 = 1.005;

/// Heuristic inflation when exposure is costed. The heuristic measures distance only, so it
/// cannot see the exposure a route must still pay; without inflation the search would expand
/// every pose cheaper than the exposure bill. Routes are then within 30% of the least cost.
pub const EXPOSURE_INFLATION: f64 = 1.3;

/// Narrowest closed-set heading bin, radians (5°). At fine steps the sector spacing φ/n is
/// a fraction of a degree; binning that finely would keep hundreds of poses per cell.
pub const MIN_HEADING_BIN: f64 = 0.0873;

/// A search node: a pose on the heading lattice, or the goal reached by the analytic shot.
#[derive(Debug, Clone)]
struct Pose {
    position: Point,
    /// Math angle of the last step; `None` at a start with a free heading.
    angle: Option<f64>,
    at_goal: bool,
}

/// Closed-set key: position cell and heading bin.
type PoseKey = (i64, i64, i64);

/// The search's fixed parameters and the world it runs in.
struct Lattice<'w> {
    world: &'w World,
    goal: Point,
    step: f64,
    /// Largest heading change per step φ, radians.
    phi: f64,
    /// Heading spacing φ/n of the sector's successors.
    dpsi: f64,
    heading_bins: i64,
    /// Width of a closed-set heading bin, radians: at least [`MIN_HEADING_BIN`].
    bin_width: f64,
    bins_per_turn: i64,
    exposure_weight: f64,
}

impl Lattice<'_> {
    /// Cost of a lethal-free leg, `None` for a lethal one.
    fn leg_cost(&self, a: &Point, b: &Point) -> Option<f64> {
        self.world
            .lethal_free_exposure(a, b, 0.0)
            .map(|exposure| (b - a).norm() + self.exposure_weight * exposure)
    }

    /// One pose per step-sized cell and heading bin: finer cells multiply the states without
    /// shortening the route once it is smoothed.
    fn key(&self, pose: &Pose) -> PoseKey {
        if pose.at_goal {
            return (i64::MAX, i64::MAX, i64::MAX);
        }
        #[allow(clippy::cast_possible_truncation)]
        let bin = pose.angle.map_or(-1, |a| {
            ((wrap_angle(a) / self.bin_width).round() as i64).rem_euclid(self.bins_per_turn)
        });
        #[allow(clippy::cast_possible_truncation)]
        let cell = |v: f64| (v / self.step).floor() as i64;
        (cell(pose.position.x), cell(pose.position.y), bin)
    }

    fn successors(&self, pose: &Pose) -> Vec<(Pose, f64)> {
        let mut out = Vec::with_capacity(2 * SECTOR_DIVISIONS as usize + 2);
        let p = pose.position;
        // Analytic shot: straight to the goal when that turn fits in one step.
        let to_goal = direction(&p, &self.goal);
        let turn = pose.angle.map_or(0.0, |a| turn_between(a, to_goal));
        let distance = (self.goal - p).norm();
        let r_min = self.world.vehicle.min_turn_radius_m;
        if turn <= self.phi + 1e-12
            && r_min * (turn / 2.0).tan() <= distance
            && let Some(cost) = self.leg_cost(&p, &self.goal)
        {
            let shot = Pose {
                position: self.goal,
                angle: Some(to_goal),
                at_goal: true,
            };
            out.push((shot, cost));
        }
        // The forward sector, or every lattice heading at a start with a free heading.
        let (first, count) = match pose.angle {
            Some(a) => (
                a - f64::from(SECTOR_DIVISIONS) * self.dpsi,
                2 * SECTOR_DIVISIONS as usize + 1,
            ),
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            None => (0.0, self.heading_bins as usize),
        };
        for k in 0..count {
            #[allow(clippy::cast_precision_loss)]
            let angle = first + k as f64 * self.dpsi;
            let next = p + unit(angle) * self.step;
            if !self.world.bounds.contains(&next) {
                continue;
            }
            if let Some(cost) = self.leg_cost(&p, &next) {
                let pose = Pose {
                    position: next,
                    angle: Some(angle),
                    at_goal: false,
                };
                out.push((pose, cost));
            }
        }
        out
    }
}

/// Runs the improved A* and post-processes its path. Returns the route's waypoints and the
/// number of nodes expanded.
///
/// # Errors
/// The search's failure (exhausted or over budget).
pub fn plan_improved(
    world: &World,
    problem: &Problem,
) -> Result<(Vec<Point>, usize), SearchFailure> {
    let phi = world.vehicle.max_turn_per_step();
    let dpsi = phi / f64::from(SECTOR_DIVISIONS);
    #[allow(clippy::cast_possible_truncation)]
    let lattice = Lattice {
        world,
        goal: problem.goal,
        step: world.vehicle.step_m,
        phi,
        dpsi,
        heading_bins: (TAU / dpsi).round() as i64,
        bin_width: dpsi.max(MIN_HEADING_BIN),
        bins_per_turn: (TAU / dpsi.max(MIN_HEADING_BIN)).round() as i64,
        exposure_weight: problem.exposure_weight,
    };
    let inflation = if problem.exposure_weight > 0.0 {
        EXPOSURE_INFLATION
    } else {
        LENGTH_INFLATION
    };
    let tangent = TangentHeuristic::new(world, &problem.goal);
    let heuristic = |pose: &Pose| {
        if pose.at_goal {
            0.0
        } else if let Some(t) = &tangent {
            inflation * t.estimate(world, &pose.position)
        } else {
            inflation * (problem.goal - pose.position).norm()
        }
    };
    let start = Pose {
        position: problem.start,
        angle: problem.start_angle,
        at_goal: false,
    };
    let Found { path, expanded, .. } = astar(
        start,
        |pose| lattice.key(pose),
        |pose| lattice.successors(pose),
        heuristic,
        |pose: &Pose| pose.at_goal,
        &problem.limits,
    )?;
    let smoother = Smoother {
        world,
        exposure_weight: problem.exposure_weight,
        start_angle: problem.start_angle,
        min_turn_radius: world.vehicle.min_turn_radius_m,
    };
    let raw: Vec<Point> = path.iter().map(|pose| pose.position).collect();
    Ok((smoother.tighten(smoother.shortcut_flyable(&raw)), expanded))
}
