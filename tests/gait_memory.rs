//! The memory budget of gait files (`gait_file::MAX_SOLVER_BYTES`): a long
//! ANYmal phase under `MAX_NODES` is refused at build with the estimate,
//! the budget and the fix, before anything is allocated; and the estimate
//! bounds the real per-node footprint, measured with a counting allocator
//! (the peak of building the problem, the solver and one iteration, in
//! every second-order mode) on ANYmal and the planar quadruped.

use rbdgen::robots::anymal::Generated as Anymal;
use rbdgen::robots::planar_quadruped::Generated as Planar;
use rbdgen_gaits::gait_file::{self, Defaults, MAX_NODES};
use rbdgen_runtime::ResidualDerivatives;
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// What `rbdgen ddp --gait` adds for a shipped robot: its URDF efforts.
fn defaults(robot: &str) -> Defaults {
    Defaults {
        effort_limits: rbdgen::robots::find(robot).and_then(rbdgen::robots::effort_limits),
    }
}

/// The system allocator, counting the live bytes and their peak.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
/// One measurement at a time (the tests of this file run in parallel).
static ONE: Mutex<()> = Mutex::new(());

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        unsafe { System.dealloc(p, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

const ANYMAL: &str = r#"format = 1
robot = "anymal"
[initial]
state = "../../runtime/gaits/data/anymal.standing.json"
[costs.control]
weight = 0.1
[costs.friction]
mu = 0.7
kind = "linear"
weight = 10.0
[costs.state_bounds]
weight = 1e3
[solver]
mode = "MODE"
[[phases]]
contacts = ["LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"]
knots = KNOTS
h = 0.01
"#;

const PLANAR: &str = r#"format = 1
robot = "planar_quadruped"
[initial]
q = [0.0, -0.1485, -0.1257, 1.0996, -2.1991, 0.7854, -2.042]
[costs.control]
weight = 0.02
[solver]
mode = "MODE"
[[phases]]
contacts = ["back_foot", "front_foot"]
knots = KNOTS
h = 0.001
"#;

fn text(template: &str, mode: &str, knots: usize) -> String {
    template
        .replace("MODE", mode)
        .replace("KNOTS", &knots.to_string())
}

/// The peak bytes of building, starting and iterating once.
fn footprint<R: ResidualDerivatives + Clone>(robot: R, name: &str, text: &str) -> usize {
    let file = gait_file::parse(text, Path::new("examples/gaits/probe.toml")).unwrap();
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let mut solver = file
        .build(robot, &defaults(name))
        .unwrap()
        .solver()
        .unwrap();
    solver.iterate();
    drop(solver);
    PEAK.load(Ordering::Relaxed) - base
}

/// The refusal of a phase of `MAX_NODES - 1` knots on ANYmal.
fn refusal() -> String {
    let t = text(ANYMAL, "mrneac", MAX_NODES - 1);
    let file = gait_file::parse(&t, Path::new("examples/gaits/probe.toml")).unwrap();
    let e = file
        .build(Anymal::new(), &defaults("anymal"))
        .err()
        .expect("refused");
    e.to_string()
}

fn measured_kib<R: ResidualDerivatives + Clone>(
    robot: impl Fn() -> R,
    name: &str,
    template: &str,
) -> f64 {
    let _one = ONE.lock().unwrap_or_else(|e| e.into_inner());
    let (a, b) = (20, 60);
    ["mrneac", "tensor", "none"]
        .iter()
        .map(|mode| {
            let fa = footprint(robot(), name, &text(template, mode, a));
            let fb = footprint(robot(), name, &text(template, mode, b));
            fb.saturating_sub(fa) as f64 / (b - a) as f64 / 1024.0
        })
        .fold(0.0, f64::max)
}

#[test]
fn a_long_anymal_phase_is_refused_by_the_memory_budget() {
    // 19 999 knots: under MAX_NODES, about 5 GiB of solver on ANYmal
    let shown = refusal();
    assert!(
        shown.contains("probe.toml:17: phases[0].knots: the solver would need about 10")
            && shown.contains("(about 544 KiB a node on this robot), over the budget of 2048 MiB (MAX_SOLVER_BYTES): at most 3855 nodes fit")
            && shown.contains("fix: use fewer knots"),
        "{shown}"
    );
}

#[test]
fn the_estimate_bounds_the_measured_footprint() {
    let kib = |b: f64| b / 1024.0;
    for (name, est, real) in [
        (
            "anymal",
            kib(gait_file::bytes_per_node(&Anymal::new())),
            measured_kib(Anymal::new, "anymal", ANYMAL),
        ),
        (
            "planar_quadruped",
            kib(gait_file::bytes_per_node(&Planar::new())),
            measured_kib(Planar::new, "planar_quadruped", PLANAR),
        ),
    ] {
        println!("{name}: estimate {est:.1} KiB a node, measured {real:.1} KiB");
        assert!(est >= real, "{name}: estimate {est} < measured {real} KiB");
        assert!(
            est <= 1.5 * real,
            "{name}: estimate {est} > 1.5 x measured {real} KiB"
        );
    }
}

#[test]
#[ignore = "prints the measured footprints (cargo test --test gait_memory -- --ignored --nocapture)"]
fn print_footprints() {
    let (a, b) = (20, 60);
    for mode in ["mrneac", "tensor", "none"] {
        let anymal = |n| footprint(Anymal::new(), "anymal", &text(ANYMAL, mode, n));
        let planar = |n| footprint(Planar::new(), "planar_quadruped", &text(PLANAR, mode, n));
        for (name, fa, fb) in [
            ("anymal", anymal(a), anymal(b)),
            ("planar", planar(a), planar(b)),
        ] {
            let kib = (fb - fa) as f64 / (b - a) as f64 / 1024.0;
            println!("{name} {mode}: {fa} {fb} bytes -> {kib:.1} KiB a node");
        }
    }
}
