//! In-process planning throughput, the yardstick for the service's load check: plans a
//! scenario file in a loop on one thread per core for a few seconds and prints plans/s.
//! `cargo run --release --example throughput -- examples/scenarios/paper-3.json 10`

use std::sync::atomic::{AtomicUsize, Ordering};

/// The service's allocator, so that the comparison is like for like.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;
use std::time::{Duration, Instant};
use uav_planner::{PlanRequest, plan};

fn main() {
    let mut args = std::env::args().skip(1);
    let file = args
        .next()
        .unwrap_or_else(|| "examples/scenarios/paper-3.json".to_owned());
    let seconds: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(10);
    let request: PlanRequest =
        serde_json::from_str(&std::fs::read_to_string(&file).expect("readable file"))
            .expect("a plan request");
    let threads = std::thread::available_parallelism().map_or(2, usize::from);
    let done = AtomicUsize::new(0);
    let began = Instant::now();
    let until = began + Duration::from_secs(seconds);
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                while Instant::now() < until {
                    plan(&request).expect("the scenario plans");
                    done.fetch_add(1, Ordering::Relaxed);
                }
            });
        }
    });
    #[allow(clippy::cast_precision_loss)]
    let rate = done.load(Ordering::Relaxed) as f64 / began.elapsed().as_secs_f64();
    println!("{threads} threads: {rate:.0} plans/s");
}
