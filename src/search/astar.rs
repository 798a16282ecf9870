//! The paper's improved A*: each pose expands only into its forward sector, `2n + 1` steps of
//! length L at headings ψ + k·φ/n, so every step respects the turn limit. An analytic shot
//! closes on the goal, the tangent-graph heuristic steers around known threats, and the raw
//! path is shortcut and tightened into a short flyable route.

use crate::model::flyability::Departure;
use crate::model::geometry::{
    COUNT_ROUNDING, NO_TURN_RAD, Point, direction, fillet_shortening, fillet_tangent,
    polyline_length, turn_onto, turn_then_straight_length, unit, wrap_angle,
};
use crate::model::world::World;
use crate::search::bounded::{Found, SearchFailure, SearchLimits, astar};
use crate::search::guide::guided_route;
use crate::search::problem::{Algorithm, Problem, RouteSearch};
use crate::search::smoothing::Smoother;
use crate::search::tangent::{TangentHeuristic, shortest_round};
use std::cell::OnceCell;
use std::f64::consts::TAU;

/// Successors on each side of the current heading (`n` in the paper): `2n + 1` per node.
pub const SECTOR_DIVISIONS: i32 = 3;

/// Heuristic inflation of the first, fast shortest-route search (`exposure_weight` 0).
pub const FAST_LENGTH_INFLATION: f64 = 1.2;

/// Heuristic inflation of the fast search in a world where something moves or has a window:
/// there a dodge round what crosses the way fans the search out over space and time (50 000
/// to 120 000 expansions at 1.2 among a few hundred aircraft), and the smoother takes back
/// most of what a greedier search adds.
pub const TIMED_LENGTH_INFLATION: f64 = 1.5;

/// Heuristic inflation of the careful shortest-route search. The lattice path zig-zags around
/// the straight line the heuristic measures, so an exact heuristic would expand a wide band
/// of ties; 0.5% makes the search follow the heuristic while keeping it from preferring a way
/// around the threats that is more than 0.5% longer than the best.
pub const LENGTH_INFLATION: f64 = 1.005;

/// A fast route longer than the exact shortest by more than this fraction is searched again.
pub const RETRY_ABOVE_EXACT: f64 = 0.001;

/// Effort of the cost-aware search, in multiples of the candidates' expansions (and of the
/// careful search where something moves, in multiples of the fast one's).
const AWARE_EFFORT: usize = 4;

/// Fewest expansions those searches are given: a short fast search says little of how far
/// the next must wander.
const MIN_AWARE_EXPANSIONS: usize = 4096;

/// Heuristic inflation of the careful shortest-route search in a world where something moves
/// or has a window (the cost-aware search's: measured among 1000 aircraft in
/// docs/benchmarks.md).
pub const TIMED_CAREFUL_INFLATION: f64 = EXPOSURE_INFLATION;

/// Heuristic inflation of the cost-aware search. The heuristic measures distance only, so it
/// cannot see the exposure a route must still pay; without inflation the search would expand
/// every pose cheaper than the exposure bill.
pub const EXPOSURE_INFLATION: f64 = 1.3;

/// Narrowest closed-set heading bin, radians (5°). At fine steps the sector spacing φ/n is
/// a fraction of a degree; binning that finely would keep hundreds of poses per cell.
pub const MIN_HEADING_BIN: f64 = 0.0873;

/// Most headings a start with a free heading expands into (every half degree): a fine
/// lattice's φ/n spacing would make that one expansion as large as the lattice is fine.
pub const MAX_START_HEADINGS: usize = 720;

/// A search node: a pose on the heading lattice, or the goal reached by the analytic shot.
#[derive(Debug, Clone)]
struct Node {
    position: Point,
    /// Math angle of the last step; `None` at a start with a free heading.
    angle: Option<f64>,
    at_goal: bool,
    /// Corners flown before `position` since the previous node: a start's lead-in corner, or
    /// the turning steps the analytic shot took before its straight leg.
    via: Vec<Point>,
    /// Whether the straight line to the goal is lethal-free from here.
    sees_goal: bool,
    /// Largest turn onto the next leg: φ, or less at a start with a tight departure.
    turn_limit: f64,
    /// Whether the flown path begins here (the start): a turn then starts here, from a
    /// lead-in corner ahead, instead of using the leg behind.
    path_begins: bool,
    /// Length of the flown path from the start to here, metres (each corner's fillet
    /// taken off the polyline's): with the cruise speed, when the aircraft is here.
    flown: f64,
}

impl Node {
    fn on_lattice(lattice: &Lattice, position: Point, angle: Option<f64>, flown: f64) -> Self {
        Node {
            position,
            angle,
            at_goal: false,
            via: Vec::new(),
            sees_goal: lattice
                .world
                .segment_is_clear(&position, &lattice.goal, lattice.allowance),
            turn_limit: lattice.phi,
            path_begins: false,
            flown,
        }
    }

    fn departure(&self) -> Departure {
        Departure {
            angle: self.angle,
            max_turn: self.turn_limit,
            path_begins: self.path_begins,
        }
    }
}

/// Closed-set key: position cell, heading bin and (where things move) time bin.
type NodeKey = (i64, i64, i64, i64);

/// Width of a closed-set time bin where threats or zones move, in steps flown: reaching a
/// cell later is another state there (a window may have closed, a threat moved on), so a
/// route may wait out a window by flying further.
const TIME_BIN_STEPS: f64 = 4.0;

/// Turn towards `target` at the full rate, one step at a time, until it is within one step's
/// turn, then fly straight to it; a path that begins at `from` turns from there (through a
/// lead-in corner, see [`Departure::lead_in`]). Returns the points after `from` (the target
/// last) and the summed cost of their legs by `leg` (`None` for a leg that may not be flown);
/// `None` when a leg is refused or leaves the bounds, or the target lies inside the turning
/// circle.
pub fn turn_and_shoot(
    world: &World,
    from: Point,
    departure: Departure,
    target: &Point,
    mut leg: impl FnMut(&Point, &Point) -> Option<f64>,
) -> Option<(Vec<Point>, f64)> {
    let phi = world.vehicle.max_turn_per_step();
    let r_min = world.vehicle.min_turn_radius_m;
    let mut here = departure;
    here.max_turn = departure.max_turn.min(phi);
    let mut p = from;
    let mut points = Vec::new();
    let mut cost = 0.0;
    // Half a turn at the full rate aligns with any target outside the turning circle.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let max_turning_steps = (std::f64::consts::PI / phi).ceil() as usize + 1;
    for _ in 0..=max_turning_steps {
        let toward = direction(&p, target);
        let turn = here.angle.map_or(0.0, |a| wrap_angle(toward - a));
        // From a path's beginning the arc starts here, so the turn onto the target is that of
        // the arc-then-tangent path; mid-route the corner sits here.
        let shot_turn = match here.angle {
            Some(a) if here.path_begins => turn_onto(&p, a, target, r_min),
            _ => Some(turn),
        };
        if let Some(shot) = shot_turn.filter(|t| t.abs() <= here.max_turn + NO_TURN_RAD) {
            if !here.path_begins && fillet_tangent(r_min, shot) > (target - p).norm() {
                return None;
            }
            if let Some(corner) = here.lead_in(&p, shot, r_min) {
                cost += leg(&p, &corner)?;
                points.push(corner);
                p = corner;
            }
            cost += leg(&p, target)?;
            points.push(*target);
            return Some((points, cost));
        }
        let step_turn = here.max_turn * turn.signum();
        if let Some(corner) = here.lead_in(&p, step_turn, r_min) {
            if !world.bounds.contains(&corner) {
                return None;
            }
            cost += leg(&p, &corner)?;
            points.push(corner);
            p = corner;
        }
        let next_angle = here.angle.map_or(toward, |a| a + step_turn);
        let next = p + unit(next_angle) * world.vehicle.step_m;
        if !world.bounds.contains(&next) {
            return None;
        }
        cost += leg(&p, &next)?;
        points.push(next);
        p = next;
        here = Departure::mid_route(Some(next_angle), phi);
    }
    None
}

/// The search's fixed parameters and the world it runs in.
struct Lattice<'w> {
    world: &'w World,
    goal: Point,
    step: f64,
    /// Largest heading change per step φ, radians.
    phi: f64,
    /// Heading spacing φ/n of the sector's successors.
    dpsi: f64,
    /// Headings tried from a start with a free heading: the lattice's, at most
    /// [`MAX_START_HEADINGS`].
    start_headings: usize,
    /// Width of a closed-set heading bin, radians: at least [`MIN_HEADING_BIN`].
    bin_width: f64,
    bins_per_turn: i64,
    exposure_weight: f64,
    /// Extra distance legs keep from the lethal circles for the arcs at their corners
    /// ([`crate::model::world::Vehicle::step_arc_allowance`]).
    allowance: f64,
    min_turn_radius: f64,
    /// Mission time at the start, seconds.
    start_time: f64,
    /// How far the legs' times may be from the flown path's ([`Problem::time_slack_s`]).
    time_slack: f64,
}

impl Lattice<'_> {
    /// Cost of a lethal-free leg flown `flown` metres after the start (against moving
    /// threats as they are then), `None` for a lethal one.
    fn leg_cost(&self, a: &Point, b: &Point, flown: f64) -> Option<f64> {
        self.world.timed_leg_cost(
            a,
            b,
            self.start_time + flown / self.world.vehicle.speed_mps,
            self.allowance,
            self.exposure_weight,
            self.time_slack,
        )
    }

    /// One pose per step-sized cell and heading bin: finer cells multiply the states without
    /// shortening the route once it is smoothed.
    fn key(&self, pose: &Node) -> NodeKey {
        if pose.at_goal {
            return (i64::MAX, i64::MAX, i64::MAX, i64::MAX);
        }
        #[allow(clippy::cast_possible_truncation)]
        let bin = pose.angle.map_or(-1, |a| {
            ((wrap_angle(a) / self.bin_width).round() as i64).rem_euclid(self.bins_per_turn)
        });
        #[allow(clippy::cast_possible_truncation)]
        let cell = |v: f64| (v / self.step).floor() as i64;
        let time_bin = if self.world.has_time() {
            cell(pose.flown / TIME_BIN_STEPS)
        } else {
            0
        };
        (cell(pose.position.x), cell(pose.position.y), bin, time_bin)
    }

    /// The analytic shot from `pose` to the goal (see [`turn_and_shoot`]).
    fn analytic_shot(&self, pose: &Node) -> Option<(Node, f64)> {
        // The shot's legs come in the order they are flown.
        let mut flown = pose.flown;
        let (mut points, cost) = turn_and_shoot(
            self.world,
            pose.position,
            pose.departure(),
            &self.goal,
            |a, b| {
                let cost = self.leg_cost(a, b, flown);
                flown += (b - a).norm();
                cost
            },
        )?;
        let arrival = points.pop()?;
        let last = points.last().copied().unwrap_or(pose.position);
        let goal = Node {
            position: arrival,
            angle: Some(direction(&last, &arrival)),
            at_goal: true,
            via: points,
            sees_goal: true,
            turn_limit: self.phi,
            path_begins: false,
            flown,
        };
        Some((goal, cost))
    }

    fn successors(&self, pose: &Node) -> Vec<(Node, f64)> {
        let mut out = Vec::with_capacity(2 * SECTOR_DIVISIONS as usize + 2);
        let p = pose.position;
        // The shot mostly fails while a threat hides the goal; only try it once one does not.
        if pose.sees_goal {
            out.extend(self.analytic_shot(pose));
        }
        // The forward sector, or every lattice heading at a start with a free heading.
        let (first, count) = match pose.angle {
            Some(a) => {
                #[allow(clippy::cast_possible_truncation)]
                let reach = ((pose.turn_limit / self.dpsi + COUNT_ROUNDING).floor() as i32)
                    .clamp(0, SECTOR_DIVISIONS);
                #[allow(clippy::cast_sign_loss)]
                let count = 2 * reach as usize + 1;
                (a - f64::from(reach) * self.dpsi, count)
            }
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            None => (0.0, self.start_headings),
        };
        let spacing = if pose.angle.is_some() {
            self.dpsi
        } else {
            #[allow(clippy::cast_precision_loss)]
            let spacing = TAU / self.start_headings as f64;
            spacing
        };
        let departure = pose.departure();
        for k in 0..count {
            #[allow(clippy::cast_precision_loss)]
            let angle = first + k as f64 * spacing;
            let mut from = p;
            let mut via = Vec::new();
            let mut cost = 0.0;
            let turn = pose.angle.map_or(0.0, |a| angle - a);
            // Flown on its fillet, the corner here is passed sooner than the polyline says:
            // over a long route with many corners, seconds sooner where other aircraft pass.
            let mut flown = pose.flown;
            if !departure.path_begins {
                flown -= fillet_shortening(self.min_turn_radius, turn);
            }
            if let Some(corner) = departure.lead_in(&p, turn, self.min_turn_radius) {
                let Some(lead) = self.leg_cost(&p, &corner, flown) else {
                    continue;
                };
                cost += lead;
                flown += (corner - p).norm();
                via.push(corner);
                from = corner;
            }
            let next = from + unit(angle) * self.step;
            if !self.world.bounds.contains(&next) {
                continue;
            }
            if let Some(step) = self.leg_cost(&from, &next, flown) {
                let mut pose = Node::on_lattice(self, next, Some(angle), flown + self.step);
                pose.via = via;
                out.push((pose, cost + step));
            }
        }
        out
    }
}

/// The paper's improved A* as a route search.
#[derive(Debug, Clone, Copy)]
pub struct ImprovedAstar;

impl RouteSearch for ImprovedAstar {
    fn algorithm(&self) -> Algorithm {
        Algorithm::Astar
    }

    fn search(
        &self,
        world: &World,
        problem: &Problem,
    ) -> Result<(Vec<Point>, usize), SearchFailure> {
        search_improved(world, problem)
    }
}

/// Runs the improved A* and post-processes its path. Returns the route's waypoints and the
/// number of nodes expanded.
///
/// Shortest routes (`exposure_weight` 0): see `search_shortest`. With exposure costed the
/// heuristic cannot see the exposure still to pay, so one inflated search alone settles for
/// routes through the bands; three candidates are planned and the cheapest kept: the
/// cost-aware search, the shortest lethal-free route, and the shortest route that stays out
/// of every exposure band (where one exists). Each is then tightened against the real cost.
///
/// # Errors
/// The cost-aware search's failure (exhausted or over budget).
fn search_improved(world: &World, problem: &Problem) -> Result<(Vec<Point>, usize), SearchFailure> {
    let tangent = LazyHeuristic::new(world, problem);
    // Where no band exposes, a route's cost is its length whatever the weight.
    if problem.exposure_weight <= 0.0 || !world.has_exposure() {
        return search_shortest(world, problem, &|| tangent.get(), true)
            .map(|shortest| (shortest.route, shortest.expanded));
    }
    let smoother = Smoother::new(world, problem);
    let cost = |route: &[Point]| smoother.route_cost(route).unwrap_or(f64::INFINITY);
    let lengths_only = Problem {
        exposure_weight: 0.0,
        ..*problem
    };
    // The candidates only need the right way around the threats: fast searches suffice.
    let mut candidates = Vec::new();
    let mut expanded = 0;
    let mut first_failure = None;
    let mut guided = 0;
    let banded = world.with_exposure_as_lethal().filter(|banded| {
        banded.lethal_circle_at(&problem.start).is_none()
            && banded.lethal_circle_at(&problem.goal).is_none()
    });
    for candidate_world in std::iter::once(world).chain(banded.as_ref()) {
        let left = Problem {
            limits: problem.limits.less(expanded),
            ..lengths_only
        };
        let candidate_tangent = LazyHeuristic::new(candidate_world, problem);
        // The lethal circles' heuristic also bounds the way round the larger bands.
        let heuristic = || {
            if std::ptr::eq(candidate_world, world) {
                tangent.get()
            } else {
                candidate_tangent.get().or_else(|| tangent.get())
            }
        };
        match search_shortest(candidate_world, &left, &heuristic, false) {
            Ok(shortest) => {
                expanded += shortest.expanded;
                guided += usize::from(shortest.guided);
                // A guide already follows its circles; a searched route is pulled tight.
                candidates.push(if shortest.guided {
                    shortest.route
                } else {
                    smoother.tighten(shortest.route)
                });
            }
            Err(failure) => {
                expanded += failure.expanded();
                first_failure.get_or_insert(failure);
            }
        }
    }
    // When every candidate flew its guide, the cost-aware search is skipped: it costs a
    // lattice search at the step length, and the guides are the two ways round the threats
    // it would mix (trade-off measured in docs/benchmarks.md).
    if guided > 0 && guided == candidates.len() {
        return candidates
            .into_iter()
            .min_by(|a, b| cost(a).total_cmp(&cost(b)))
            .map(|best| (best, expanded))
            .ok_or(SearchFailure::Exhausted { expanded });
    }
    // The cost-aware search may mix the two; it gets a few times their effort when they
    // found something, since it can wander far before it pays off.
    let left = problem.limits.less(expanded);
    let limits = if candidates.is_empty() {
        left
    } else {
        SearchLimits {
            max_expansions: left
                .max_expansions
                .min((AWARE_EFFORT * expanded).max(MIN_AWARE_EXPANSIONS)),
            ..left
        }
    };
    let aware = Problem { limits, ..*problem };
    match search_and_smooth(world, &aware, tangent.get(), EXPOSURE_INFLATION) {
        Ok((route, more)) => {
            expanded += more;
            candidates.push(route);
        }
        Err(failure) if candidates.is_empty() => return Err(first_failure.unwrap_or(failure)),
        Err(_) => {}
    }
    candidates
        .into_iter()
        .min_by(|a, b| cost(a).total_cmp(&cost(b)))
        .map(|best| (best, expanded))
        .ok_or(SearchFailure::Exhausted { expanded })
}

/// A world's tangent heuristic, built when first asked for: it costs most of a plan that its
/// guide flies, and a guide close enough to the bound round its own circles never needs it.
struct LazyHeuristic<'w> {
    world: &'w World,
    start: Point,
    goal: Point,
    built: OnceCell<Option<TangentHeuristic>>,
}

impl<'w> LazyHeuristic<'w> {
    fn new(world: &'w World, problem: &Problem) -> Self {
        LazyHeuristic {
            world,
            start: problem.start,
            goal: problem.goal,
            built: OnceCell::new(),
        }
    }

    fn get(&self) -> Option<&TangentHeuristic> {
        self.built
            .get_or_init(|| TangentHeuristic::new(self.world, &self.start, &self.goal))
            .as_ref()
    }
}

/// A shortest route found, and how.
struct Shortest {
    route: Vec<Point>,
    expanded: usize,
    /// Whether it is the guide's (the root's analytic expansion), not a lattice search's.
    guided: bool,
}

/// Shortest routes: first the root's analytic expansion along the guide, taken when its
/// route is within [`RETRY_ABOVE_EXACT`] of the exact shortest length (known from the tangent
/// graph in small worlds; first compared with the bound round the guide's own circles, which
/// is below it and far cheaper); else a search with the heuristic inflated by 20%, which is fast;
/// if `careful` and its smoothed route is still further off, the search runs again with the
/// mild [`LENGTH_INFLATION`]. The shortest route found is kept.
fn search_shortest<'h>(
    world: &World,
    problem: &Problem,
    tangent: &dyn Fn() -> Option<&'h TangentHeuristic>,
    careful: bool,
) -> Result<Shortest, SearchFailure> {
    let within = |length: f64, bound: f64| length <= bound * (1.0 + RETRY_ABOVE_EXACT);
    let close_enough = |length: f64| {
        tangent()
            .and_then(TangentHeuristic::shortest_from_start)
            .is_none_or(|exact| within(length, exact))
    };
    // The guide goes round what stays; it is taken only if it also misses what moves.
    let guided =
        guided_route(world, &problem.start, &problem.goal, &problem.departure).filter(|guide| {
            world
                .waypoints_meet_moving(
                    &guide.waypoints,
                    problem.departure.angle,
                    problem.start_time_s,
                )
                .is_none()
        });
    let with_guide = |route: Vec<Point>, expanded: usize| Shortest {
        route,
        expanded: expanded + 1,
        guided: true,
    };
    if let Some(guide) = &guided {
        let length = polyline_length(&guide.waypoints);
        let own_bound = || {
            shortest_round(
                world,
                guide.circles.iter().copied(),
                &problem.start,
                &problem.goal,
            )
            .is_some_and(|bound| within(length, bound))
        };
        // Bent round polygon corners, the guide turns at R_min where the turn-free exact
        // length has a point: no bound is known to compare it with.
        if guide.round_area_corners
            || !TangentHeuristic::applies(world)
            || own_bound()
            || close_enough(length)
        {
            return Ok(with_guide(guide.waypoints.clone(), 0));
        }
    }
    let guided = guided.map(|guide| guide.waypoints);
    let (fast, fast_expanded) =
        match search_and_smooth(world, problem, tangent(), fast_inflation(world)) {
            Ok(found) => found,
            // A guide longer than the bound still beats no route at all.
            Err(failure) => {
                return guided
                    .map(|route| with_guide(route, failure.expanded()))
                    .ok_or(failure);
            }
        };
    let shortest = |searched: Vec<Point>, expanded: usize| match &guided {
        Some(route) if polyline_length(route) < polyline_length(&searched) => {
            with_guide(route.clone(), expanded)
        }
        _ => Shortest {
            route: searched,
            expanded,
            guided: false,
        },
    };
    let fast = shortest(fast, fast_expanded);
    if !careful || close_enough(polyline_length(&fast.route)) {
        return Ok(fast);
    }
    let left = problem.limits.less(fast.expanded);
    // Where something moves, a near-exact search fans out over every dodge: a greedier one,
    // given a few times the fast search's effort, takes back most of what that left.
    let (inflation, limits) = if world.has_time() {
        let effort = (AWARE_EFFORT * fast.expanded).max(MIN_AWARE_EXPANSIONS);
        (
            TIMED_CAREFUL_INFLATION,
            SearchLimits {
                max_expansions: left.max_expansions.min(effort),
                ..left
            },
        )
    } else {
        (LENGTH_INFLATION, left)
    };
    let left = Problem { limits, ..*problem };
    // The careful search only improves on a route already found: out of budget, keep that.
    Ok(
        match search_and_smooth(world, &left, tangent(), inflation) {
            Ok((careful, more)) if polyline_length(&careful) < polyline_length(&fast.route) => {
                shortest(careful, fast.expanded + more)
            }
            Ok((_, more)) => Shortest {
                expanded: fast.expanded + more,
                ..fast
            },
            Err(failure) => Shortest {
                expanded: fast.expanded + failure.expanded(),
                ..fast
            },
        },
    )
}

/// The fast search's heuristic inflation in `world`.
fn fast_inflation(world: &World) -> f64 {
    if world.has_time() {
        TIMED_LENGTH_INFLATION
    } else {
        FAST_LENGTH_INFLATION
    }
}

/// One search with the heuristic inflated by `inflation`, then smoothing.
fn search_and_smooth(
    world: &World,
    problem: &Problem,
    tangent: Option<&TangentHeuristic>,
    inflation: f64,
) -> Result<(Vec<Point>, usize), SearchFailure> {
    let phi = world.vehicle.max_turn_per_step();
    let dpsi = phi / f64::from(SECTOR_DIVISIONS);
    // Closed-set heading bins never wider than one step's turn, or turning poses would merge
    // with straight ones and the search could not hold a gentle turn.
    let bin_width = dpsi.max(MIN_HEADING_BIN.min(phi));
    #[allow(clippy::cast_possible_truncation)]
    let lattice = Lattice {
        world,
        goal: problem.goal,
        step: world.vehicle.step_m,
        phi,
        dpsi,
        #[allow(clippy::cast_sign_loss)]
        start_headings: ((TAU / dpsi).round() as usize).clamp(1, MAX_START_HEADINGS),
        bin_width,
        bins_per_turn: (TAU / bin_width).round() as i64,
        exposure_weight: problem.exposure_weight,
        allowance: world.vehicle.step_arc_allowance(),
        min_turn_radius: world.vehicle.min_turn_radius_m,
        start_time: problem.start_time_s,
        time_slack: problem.time_slack_s,
    };
    let r_min = world.vehicle.min_turn_radius_m;
    let heuristic = |pose: &Node| {
        if pose.at_goal {
            return 0.0;
        }
        let p = &pose.position;
        let around = match tangent {
            Some(t) if !pose.sees_goal => t.estimate_hidden(p),
            _ => (problem.goal - p).norm(),
        };
        // Heading-aware bound: the next corner may already turn by φ, then the turn rate holds.
        let turning = pose.angle.map_or(0.0, |a| {
            let off = wrap_angle(direction(p, &problem.goal) - a);
            let relaxed = a + off.signum() * off.abs().min(phi);
            turn_then_straight_length(p, relaxed, &problem.goal, r_min)
        });
        inflation * around.max(turning)
    };
    let mut start = Node::on_lattice(&lattice, problem.start, problem.departure.angle, 0.0);
    start.turn_limit = problem.departure.max_turn.min(phi);
    start.path_begins = problem.departure.path_begins;
    let Found { path, expanded, .. } = astar(
        start,
        |pose| lattice.key(pose),
        |pose| lattice.successors(pose),
        heuristic,
        |pose: &Node| pose.at_goal,
        &problem.limits,
    )?;
    let smoother = Smoother::new(world, problem);
    let raw: Vec<Point> = path
        .iter()
        .flat_map(|pose| pose.via.iter().chain(std::iter::once(&pose.position)))
        .copied()
        .collect();
    Ok((smoother.tighten(smoother.shortcut_flyable(&raw)), expanded))
}
