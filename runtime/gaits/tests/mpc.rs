//! The MPC loop closed on the plant: the planar quadruped standing in
//! place under `rbdgen_ddp::Mpc` (a 40-node, 0.4 s horizon, ticks of
//! 10 ms) on `rbdgen_sim::Plant` with +10 % trunk mass and a push; no
//! allocation per tick once every window exists; the shift's warm start
//! (a window shifted by one node equals the old one's next nodes).

mod common;

use common::alloc::allocations_in;
use rbdgen_codegen::{GenericRobot, Model, load};
use rbdgen_ddp::{DdpOptions, Mpc, SecondOrder, TickBudget};
use rbdgen_gaits::problems::anymal;
use rbdgen_gaits::problems::planar_mpc::{self, PlanarCycle, PlanarMpcSpec};
use rbdgen_runtime::Robot;
use rbdgen_sim::{FallOptions, LinearPolicy, Plant, PlantOptions, Push, Status};

fn model() -> Model {
    shipped("planar_quadruped")
}

fn shipped(name: &str) -> Model {
    load(format!(
        "{}/../../models/{name}.urdf",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

const HORIZON: usize = 40;
const TICK: f64 = 0.01;

fn options(mode: SecondOrder) -> DdpOptions {
    DdpOptions {
        mode,
        max_iterations: 100,
        ..DdpOptions::default()
    }
}

fn standing_mpc(budget: usize) -> Mpc<GenericRobot> {
    planar(PlanarCycle::Stand, budget, SecondOrder::Mrneac)
}

fn planar(cycle: PlanarCycle, budget: usize, mode: SecondOrder) -> Mpc<GenericRobot> {
    let spec = PlanarMpcSpec {
        cycle,
        ..PlanarMpcSpec::default()
    };
    let budget = TickBudget {
        max_iterations: budget,
        max_seconds: None,
    };
    let robot = GenericRobot::new(model());
    planar_mpc::mpc(robot, &spec, HORIZON, options(mode), budget).unwrap()
}

/// The plant: +10 % trunk mass, a forward push of 0.3 m/s at 0.8 s, falls
/// below 8 cm of trunk sag or 0.5 rad of pitch.
fn plant() -> Plant<GenericRobot> {
    let nominal = GenericRobot::new(model());
    let mut probe = nominal.clone();
    let ground = planar_mpc::crouch_ground(&mut probe);
    let heavy = GenericRobot::new(model().with_link_mass_scaled("body", 1.1).unwrap());
    let options = PlantOptions {
        ground_height: ground,
        pushes: vec![Push {
            time: 0.8,
            dv: [0.3, 0.0, 0.0],
        }],
        fall: FallOptions {
            min_trunk_height: Some(-0.08),
            max_tilt: Some(0.5),
        },
        ..PlantOptions::default()
    };
    Plant::new(heavy, &planar_mpc::crouch(), &[0.0; 7], options).unwrap()
}

fn set_policy(mpc: &Mpc<GenericRobot>, p: &mut LinearPolicy) {
    let (u0, x0, k0) = mpc.policy();
    p.u0.copy_from_slice(u0);
    p.x0.copy_from_slice(x0);
    p.gain.copy_from(k0);
}

/// Tracking errors (max |x|, |z|, |pitch| against the crouch) of 2 s of
/// closed loop; panics on a fall or a tick over budget.
fn closed_loop(mut mpc: Mpc<GenericRobot>, budget: usize) -> (f64, f64, f64) {
    let mut plant = plant();
    let mut policy = LinearPolicy::zeros(4, 7);
    set_policy(&mpc, &mut policy);
    let reference = planar_mpc::crouch();
    let (mut worst_z, mut worst_pitch, mut worst_x) = (0.0f64, 0.0f64, 0.0f64);
    let ticks = (2.0 / TICK).round() as usize;
    for t in 0..ticks {
        let x = plant.measure().to_vec();
        let report = mpc.tick(&x, if t == 0 { 0.0 } else { TICK }).unwrap();
        assert!(report.iterations <= budget, "tick {t}: {report:?}");
        assert!(report.cost.is_finite(), "tick {t}: {report:?}");
        set_policy(&mpc, &mut policy);
        let status = plant.advance(&policy, TICK).unwrap();
        assert!(
            !matches!(status, Status::Fallen { .. }),
            "fell at tick {t}: {status:?}"
        );
        let q = plant.q();
        worst_x = worst_x.max((q[0] - reference[0]).abs());
        worst_z = worst_z.max((q[1] - reference[1]).abs());
        worst_pitch = worst_pitch.max((q[2] - reference[2]).abs());
    }
    eprintln!(
        "tracking: |x| ≤ {worst_x:.4} m, |z| ≤ {worst_z:.4} m, |pitch| ≤ {worst_pitch:.4} rad"
    );
    (worst_x, worst_z, worst_pitch)
}

#[test]
fn standing_closed_loop_survives_mass_error_and_push() {
    let (worst_x, worst_z, worst_pitch) = closed_loop(standing_mpc(2), 2);
    assert!(worst_z < 0.03, "trunk height error {worst_z}");
    assert!(worst_pitch < 0.15, "pitch error {worst_pitch}");
    assert!(worst_x < 0.1, "drift {worst_x}");
}

/// Not yet stabilised: stepping in place (both feet → front foot → both →
/// back foot, 0.2 s each) falls at about 0.19 s (trunk tilt), before the
/// first single-foot stance: on the planar model a single foot is not a
/// static support, so this needs a dynamic gait. Kept for the next step.
#[test]
#[ignore = "falls at 0.19 s: stepping in place is not stabilised yet"]
fn stepping_in_place_closed_loop() {
    let (worst_x, worst_z, worst_pitch) =
        closed_loop(planar(PlanarCycle::Alternate, 3, SecondOrder::Mrneac), 3);
    assert!(worst_z < 0.05, "trunk height error {worst_z}");
    assert!(worst_pitch < 0.2, "pitch error {worst_pitch}");
    assert!(worst_x < 0.15, "drift {worst_x}");
}

#[test]
fn ticks_do_not_allocate_after_warm_up() {
    let mut mpc = standing_mpc(1);
    let mut plant = plant();
    let mut policy = LinearPolicy::zeros(4, 7);
    let period = mpc.gait().period();
    let mut x = vec![0.0; 14];
    let mut tick = |mpc: &mut Mpc<GenericRobot>, plant: &mut Plant<GenericRobot>| {
        x.copy_from_slice(plant.measure());
        let report = mpc.tick(&x, TICK).unwrap();
        set_policy(mpc, &mut policy);
        plant.advance(&policy, TICK).unwrap();
        report
    };
    for _ in 0..period {
        tick(&mut mpc, &mut plant);
    }
    assert_eq!(mpc.windows_built(), period);
    let n = allocations_in(|| {
        for _ in 0..2 * period {
            let r = tick(&mut mpc, &mut plant);
            assert!(!r.built);
        }
    });
    assert_eq!(n, 0, "allocations in {} ticks", 2 * period);
}

#[test]
fn shift_warm_starts_from_the_next_nodes() {
    let mut mpc = standing_mpc(0);
    let before: Vec<_> = mpc.solver().states().to_vec();
    let us: Vec<_> = mpc.solver().controls().to_vec();
    let gain = mpc.solver().gains(1).unwrap().1.clone();
    // with no iteration the plan is the shifted warm start
    let x1 = before[1].as_slice().to_vec();
    let r = mpc.tick(&x1, TICK).unwrap();
    assert_eq!((r.shift, r.offset, r.iterations), (1, 1, 0));
    let after = mpc.solver().states();
    for k in 0..HORIZON {
        assert_eq!(after[k], before[k + 1], "state {k}");
    }
    // the tail from the previous period (20 nodes back)
    assert_eq!(after[HORIZON], before[HORIZON + 1 - 20]);
    assert_eq!(mpc.solver().controls()[0], us[1]);
    let (u0, x0, k0) = mpc.policy();
    assert_eq!(u0, us[1].as_slice());
    assert_eq!(x0, before[1].as_slice());
    assert_eq!(k0, &gain);
    // half a node: no shift, the rest carried
    let r = mpc.tick(&x1, TICK / 2.0).unwrap();
    assert_eq!((r.shift, r.offset), (0, 1));
    let r = mpc.tick(&x1, TICK / 2.0).unwrap();
    assert_eq!((r.shift, r.offset), (1, 2));
    assert!(mpc.tick(&x1, -1.0).is_err());
    assert!(mpc.tick(&x1[..3], TICK).is_err());
}

/// ANYmal standing (a 25-node, 0.25 s horizon of 10 ms SE(3) nodes,
/// Gauss–Newton, one iteration per tick) for 1 s on the plant with +10 %
/// base mass and a lateral push of 0.3 m/s at 0.3 s: no fall, the base
/// back near its standing height and level.
#[test]
fn anymal_standing_closed_loop() {
    let robot = GenericRobot::new(shipped("anymal"));
    let (nv, nu) = (robot.nv(), robot.actuated().len());
    let budget = TickBudget {
        max_iterations: 1,
        max_seconds: None,
    };
    let options = anymal::options(SecondOrder::None, 50);
    let mut mpc = anymal::standing_mpc(robot.clone(), 10, 25, options, budget).unwrap();
    let x0 = anymal::standing_state(&robot).unwrap();
    let mut probe = robot.clone();
    let mut feet = vec![0.0; probe.contact_rows()];
    probe.contact_positions(&x0[..nv], &mut feet);
    let heavy = GenericRobot::new(
        shipped("anymal")
            .with_link_mass_scaled("base", 1.1)
            .unwrap(),
    );
    let options = PlantOptions {
        ground_height: feet[2],
        pushes: vec![Push {
            time: 0.3,
            dv: [0.0, 0.3, 0.0],
        }],
        fall: FallOptions {
            min_trunk_height: Some(x0[2] - 0.1),
            max_tilt: Some(0.5),
        },
        ..PlantOptions::default()
    };
    let mut plant = Plant::new(heavy, &x0[..nv], &x0[nv..], options).unwrap();
    let mut policy = LinearPolicy::zeros(nu, nv);
    let mut x = vec![0.0; 2 * nv];
    let (mut worst_z, mut worst_y, mut worst_tilt) = (0.0f64, 0.0f64, 0.0f64);
    for t in 0..100 {
        x.copy_from_slice(plant.measure());
        let r = mpc.tick(&x, if t == 0 { 0.0 } else { TICK }).unwrap();
        assert!(r.iterations <= 1 && r.cost.is_finite(), "tick {t}: {r:?}");
        set_policy(&mpc, &mut policy);
        let status = plant.advance(&policy, TICK).unwrap();
        assert!(
            !matches!(status, Status::Fallen { .. }),
            "fell at tick {t}: {status:?}"
        );
        let q = plant.q();
        worst_y = worst_y.max((q[1] - x0[1]).abs());
        worst_z = worst_z.max((q[2] - x0[2]).abs());
        worst_tilt = worst_tilt.max(q[4].abs().max(q[5].abs()));
    }
    eprintln!(
        "ANYmal tracking: |y| ≤ {worst_y:.4} m, |z| ≤ {worst_z:.4} m, tilt ≤ {worst_tilt:.4} rad"
    );
    assert!(worst_z < 0.05, "base height error {worst_z}");
    assert!(worst_tilt < 0.2, "tilt {worst_tilt}");
    assert!(worst_y < 0.15, "lateral drift {worst_y}");
}

/// Per-tick solve time (warm start, restart and iterations), median, p99
/// and max over 300 ticks after the first period, standing with +10 %
/// trunk mass and the push: Gauss–Newton and the full second order
/// (mRNEAc), 1 and 2 iterations per tick. `cargo test --release -p
/// rbdgen-gaits --test mpc -- --ignored --nocapture tick_timing`.
#[test]
#[ignore = "timing: run with --release -- --ignored --nocapture"]
fn tick_timing() {
    for (mode, name) in [
        (SecondOrder::None, "Gauss-Newton"),
        (SecondOrder::Mrneac, "mRNEAc"),
    ] {
        for budget in [1, 2] {
            let mut mpc = planar(PlanarCycle::Stand, budget, mode);
            let mut plant = plant();
            let mut policy = LinearPolicy::zeros(4, 7);
            let mut x = vec![0.0; 14];
            let period = mpc.gait().period();
            let mut times = Vec::new();
            let mut iterations = 0;
            for t in 0..period + 300 {
                x.copy_from_slice(plant.measure());
                let r = mpc.tick(&x, TICK).unwrap();
                set_policy(&mpc, &mut policy);
                plant.advance(&policy, TICK).unwrap();
                if t >= period {
                    times.push(r.seconds * 1e3);
                    iterations += r.iterations;
                }
            }
            print_times("planar", name, budget, HORIZON, times, iterations);
        }
    }
    anymal_timing();
}

fn print_times(robot: &str, name: &str, budget: usize, n: usize, mut times: Vec<f64>, it: usize) {
    times.sort_by(f64::total_cmp);
    let p = |f: f64| times[((times.len() - 1) as f64 * f).round() as usize];
    println!(
        "{robot:>7} {name:>12}, {budget} it/tick, {n} nodes: median {:.3} ms, p99 {:.3} ms, max {:.3} ms, {:.2} it/tick",
        p(0.5),
        p(0.99),
        p(1.0),
        it as f64 / times.len() as f64
    );
}

/// ANYmal standing, 50 nodes (0.5 s), one iteration per tick, 200 ticks
/// after the first period (the plant as in `anymal_standing_closed_loop`,
/// without the push).
fn anymal_timing() {
    let robot = GenericRobot::new(shipped("anymal"));
    let (nv, nu) = (robot.nv(), robot.actuated().len());
    let x0 = anymal::standing_state(&robot).unwrap();
    let mut probe = robot.clone();
    let mut feet = vec![0.0; probe.contact_rows()];
    probe.contact_positions(&x0[..nv], &mut feet);
    for (mode, name) in [
        (SecondOrder::None, "Gauss-Newton"),
        (SecondOrder::Mrneac, "mRNEAc"),
    ] {
        let budget = TickBudget {
            max_iterations: 1,
            max_seconds: None,
        };
        let options = anymal::options(mode, 50);
        let mut mpc = anymal::standing_mpc(robot.clone(), 10, 50, options, budget).unwrap();
        let heavy = shipped("anymal")
            .with_link_mass_scaled("base", 1.1)
            .unwrap();
        let options = PlantOptions {
            ground_height: feet[2],
            ..PlantOptions::default()
        };
        let mut plant =
            Plant::new(GenericRobot::new(heavy), &x0[..nv], &x0[nv..], options).unwrap();
        let mut policy = LinearPolicy::zeros(nu, nv);
        let mut x = vec![0.0; 2 * nv];
        let period = mpc.gait().period();
        let (mut times, mut iterations) = (Vec::new(), 0);
        for t in 0..period + 200 {
            x.copy_from_slice(plant.measure());
            let r = mpc.tick(&x, TICK).unwrap();
            set_policy(&mpc, &mut policy);
            plant.advance(&policy, TICK).unwrap();
            if t >= period {
                times.push(r.seconds * 1e3);
                iterations += r.iterations;
            }
        }
        print_times("ANYmal", name, 1, 50, times, iterations);
    }
}
