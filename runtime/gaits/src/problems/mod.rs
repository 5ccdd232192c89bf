//! The gaits of the seed paper and of Crocoddyl as library code: each is a
//! documented constructor generic over the robot (generated, generic, or
//! a user's), returning a [`ShootingProblem`] a user solves, inspects or
//! copies — Crocoddyl's `SimpleQuadrupedalGaitProblem` in Rust.
//!
//! * [`planar_bound`]: the planar quadruped's bound (the seed paper's
//!   Fig. 3), its PD warm start and settings;
//! * [`planar_mpc`]: the planar quadruped's gait cycles in place for the
//!   receding horizon ([`rbdgen_ddp::Mpc`]);
//! * [`mini_cheetah`]: the Mini Cheetah's 3D bound and its warm start (the
//!   physical checks of any solution are [`crate::checks`]);
//! * [`crocoddyl_phases`]: Crocoddyl's ANYmal bounding phase structure on
//!   the Mini Cheetah with Crocoddyl's quasi-static warm start;
//! * [`anymal`]: Crocoddyl's own ANYmal bounding, walking and jumping
//!   problems (`SimpleQuadrupedalGaitProblem`) term by term;
//! * here: what they share — the robot's mass, a policy simulated through
//!   a problem's hybrid dynamics, and the Wiener-noise guesses of the
//!   paper's protocol.
//!
//! Every gait module names its constructors one way: the problem after
//! the gait (`bounding`; `anymal` also `walking`, `jumping`), its warm
//! start after the method (`pd_guess`, or [`crocoddyl_phases::quasi_static`]
//! — the gait files' `[warm_start] kind`s `pd`, `gravity_pd`,
//! `quasi_static`), `solver` for the problem from its warm start, and
//! `options` where the gait has its own solver settings.
//!
//! Where these differ from the authors' code (read from their public
//! MATLAB) is said in each module's docs.

pub mod anymal;
pub mod crocoddyl_phases;
pub mod mini_cheetah;
pub mod planar_bound;
pub mod planar_mpc;

use nalgebra::DVector;
use rbdgen_ddp::problem::{NodeKind, ShootingProblem, ShootingProblemError};
use rbdgen_runtime::util::Normal;
use rbdgen_runtime::{
    ContactDynamics, ContactSubset, GRAVITY, ResidualDerivatives, Robot, TaskKinematics, TaskSpace,
};

/// The world positions of every task frame (in `TaskSpace::frames` order)
/// and the centre of mass at the state `x = [q; v]` (construction time:
/// allocates).
pub fn frame_positions<R: TaskSpace + ?Sized>(
    robot: &mut R,
    x: &[f64],
) -> (Vec<[f64; 3]>, [f64; 3]) {
    let (nv, nf) = (robot.nv(), robot.frames().len());
    let (mut pos, mut vel, mut com) = (vec![0.0; 3 * nf], vec![0.0; 3 * nf], [0.0; 3]);
    let mut pd = nalgebra::DMatrix::zeros(3 * nf, nv);
    let mut vd = nalgebra::DMatrix::zeros(3 * nf, nv);
    let mut cd = nalgebra::DMatrix::zeros(3, nv);
    let (q, v) = x[..2 * nv].split_at(nv);
    robot.task_kinematics(
        q,
        v,
        TaskKinematics {
            pos: &mut pos,
            vel: &mut vel,
            com: &mut com,
            pos_dq: pd.as_view_mut(),
            vel_dq: vd.as_view_mut(),
            com_dq: cd.as_view_mut(),
        },
    );
    let frames = pos.chunks(3).map(|p| [p[0], p[1], p[2]]).collect();
    (frames, com)
}

/// The robot's total mass (kg), from RNEA at rest: the generalized force
/// of gravity on the root's vertical prismatic coordinate `root_z` (planar
/// and floating roots have one) is `m g`, whatever the configuration. An
/// error if the robot has no `root_z` coordinate or the mass is not
/// positive.
pub fn total_mass<R: Robot + ?Sized>(robot: &mut R) -> Result<f64, ShootingProblemError> {
    let nv = robot.nv();
    let Some(iz) = (0..nv).find(|&i| robot.coordinate_name(i) == "root_z") else {
        return Err(ShootingProblemError::WrongRobot {
            problem: "the robot's total mass",
            what: "the robot has no `root_z` coordinate: give it a planar or floating root (sidecar `root = ...`)".into(),
        });
    };
    let zeros = vec![0.0; nv];
    let mut g = vec![0.0; nv];
    robot.bias(&zeros, &zeros, &mut g);
    let mass = g[iz] / GRAVITY;
    if mass > 0.0 && mass.is_finite() {
        Ok(mass)
    } else {
        Err(ShootingProblemError::WrongRobot {
            problem: "the robot's total mass",
            what: format!(
                "gravity on `root_z` gives a mass of {mass} kg: the robot's masses must be finite and positive"
            ),
        })
    }
}

/// Simulates `policy(robot, q, v) -> u` through the problem's own hybrid
/// dynamics (each phase's [`rbdgen_ddp::Integrator`] at running nodes, the impact map at
/// touchdowns) from `x0`; the controls, one per running node. A node whose
/// dynamics fail keeps the state (the guess stays finite).
pub fn simulate_policy<R: ResidualDerivatives>(
    problem: &mut ShootingProblem<R>,
    mut policy: impl FnMut(&mut ContactSubset<R>, &[f64], &[f64]) -> DVector<f64>,
) -> Vec<DVector<f64>> {
    let nv = problem.nv();
    let nodes = problem.nodes().to_vec();
    let mut x = problem.x0().to_vec();
    let mut us = Vec::new();
    let mut tau = vec![0.0; nv];
    let mut next = vec![0.0; 2 * nv];
    for node in nodes {
        let phase = node.phase();
        let h = problem.phase_h(phase);
        let integrator = problem.phase_integrator(phase);
        let robot = match node {
            NodeKind::Running { .. } => problem.phase_robot(phase),
            NodeKind::Impact { .. } => problem.impact_robot(phase),
        };
        let mut dynamics = ContactDynamics::for_robot(robot);
        let (q, v) = x.split_at(nv);
        match node {
            NodeKind::Running { .. } => {
                let u = policy(robot, q, v);
                tau.fill(0.0);
                for (k, &i) in robot.actuated().iter().enumerate() {
                    tau[i] = u[k];
                }
                if dynamics.forward(robot, q, v, &tau).is_ok()
                    && integrator
                        .advance(h, q, v, dynamics.qdd.as_slice(), &mut next)
                        .is_ok()
                {
                    x.copy_from_slice(&next);
                }
                us.push(u);
            }
            NodeKind::Impact { .. } => {
                if dynamics.impact(robot, q, v).is_ok() {
                    x[nv..].copy_from_slice(dynamics.v_plus.as_slice());
                }
            }
        }
    }
    us
}

/// Wiener-process noise over `len` samples of `dim` channels at step `h`:
/// per channel, the cumulative sum over time of `sqrt(h) N(0, 1)`, times
/// `scale` (the seed paper's protocol, summed over time as it should be;
/// the authors' code sums across channels).
pub fn wiener(rng: &mut Normal, len: usize, dim: usize, h: f64, scale: f64) -> Vec<DVector<f64>> {
    let mut w = vec![DVector::zeros(dim); len];
    let mut acc = DVector::zeros(dim);
    for wk in w.iter_mut() {
        for c in 0..dim {
            acc[c] += h.sqrt() * rng.sample();
        }
        *wk = &acc * scale;
    }
    w
}

/// The noisy initial guess of one protocol run: the nominal's states and
/// controls plus Wiener noise (state noise zero at `x0`), realization
/// `seed`.
pub fn noisy_guess(
    xs: &[DVector<f64>],
    us: &[DVector<f64>],
    h: f64,
    seed: u64,
    u_scale: f64,
    x_scale: f64,
) -> (Vec<DVector<f64>>, Vec<DVector<f64>>) {
    let mut rng = Normal::new(seed);
    let nu = us.first().map_or(0, |u| u.len());
    let nx = xs.first().map_or(0, |x| x.len());
    let wu = wiener(&mut rng, us.len(), nu, h, u_scale);
    let wx = wiener(&mut rng, xs.len(), nx, h, x_scale);
    let us: Vec<DVector<f64>> = us.iter().zip(&wu).map(|(u, w)| u + w).collect();
    let mut xs: Vec<DVector<f64>> = xs.iter().zip(&wx).map(|(x, w)| x + w).collect();
    // the initial state is given
    if let (Some(x), Some(w)) = (xs.first_mut(), wx.first()) {
        *x -= w;
    }
    (xs, us)
}

/// A warm start by PD on the actuated coordinates toward `x0`'s positions
/// (gains `kp`, `kd`) plus, in stance, the gravity torques with the weight
/// `mass g` shared equally by the contacts (their vertical rows of `Jc`),
/// clipped to `[lower, upper]` and simulated through the problem's hybrid
/// dynamics: the controls of its running nodes.
pub fn gravity_pd_guess<R: ResidualDerivatives>(
    problem: &mut ShootingProblem<R>,
    mass: f64,
    (kp, kd): (f64, f64),
    lower: &[f64],
    upper: &[f64],
) -> Vec<DVector<f64>> {
    let nv = problem.nv();
    let x0 = problem.x0().to_vec();
    let mut bias = vec![0.0; nv];
    let zeros = vec![0.0; nv];
    simulate_policy(problem, |robot, q, v| {
        let rows = robot.contact_rows();
        // gravity: g(q) at rest, minus the stance feet's share of the weight
        robot.bias(q, &zeros, &mut bias);
        if rows > 0 {
            let mut jc = nalgebra::DMatrix::zeros(rows, nv);
            robot.contact_jacobian(q, jc.as_view_mut());
            let vertical: Vec<usize> = robot
                .contacts()
                .iter()
                .scan(0, |row0, c| {
                    let z = c.axes.indices().position(|a| a == 2).map(|z| *row0 + z);
                    *row0 += c.axes.count();
                    Some(z)
                })
                .flatten()
                .collect();
            let w = mass * GRAVITY / robot.contacts().len() as f64;
            for &r in &vertical {
                for (j, b) in bias.iter_mut().enumerate() {
                    *b -= jc[(r, j)] * w;
                }
            }
        }
        let act = robot.actuated();
        DVector::from_iterator(
            act.len(),
            act.iter().enumerate().map(|(k, &i)| {
                let ff = if rows > 0 { bias[i] } else { 0.0 };
                (ff + kp * (x0[i] - q[i]) - kd * v[i]).clamp(lower[k], upper[k])
            }),
        )
    })
}

/// The references of one step phase: the CoM path, each swing foot's path
/// (one point per knot) and where each swing foot lands.
pub type FootstepPath = (Vec<[f64; 3]>, Vec<Vec<[f64; 3]>>, Vec<(usize, [f64; 3])>);

/// Crocoddyl's `createFootstepModels` path, written once (the ANYmal
/// constructors and the gait files' `step` use it): over `knots` knots the
/// feet `swing` (indices into `feet`) rise linearly to `height` at
/// mid-phase and back while moving `length` forward in x, the CoM moving
/// by their share (`swing.len() / feet.len()` of `length`). Returns the
/// [`FootstepPath`] and advances `com` and the swing feet to the step's
/// end. `knots` must be at least 1.
pub fn footstep_path(
    com: &mut [f64; 3],
    feet: &mut [[f64; 3]],
    swing: &[usize],
    (length, height, knots): (f64, f64, usize),
) -> FootstepPath {
    let share = swing.len() as f64 / feet.len() as f64;
    let n = knots as f64;
    let half = n / 2.0;
    let mut paths: Vec<Vec<[f64; 3]>> = vec![Vec::with_capacity(knots); swing.len()];
    let mut com_path = Vec::with_capacity(knots);
    for k in 0..knots {
        let kf = k as f64;
        let z = if kf < half {
            height * kf / half
        } else if kf == half {
            height
        } else {
            height * (1.0 - (kf - half) / half)
        };
        let dx = length * (kf + 1.0) / n;
        for (path, &f) in paths.iter_mut().zip(swing) {
            let p = feet[f];
            path.push([p[0] + dx, p[1], p[2] + z]);
        }
        com_path.push([com[0] + dx * share, com[1], com[2]]);
    }
    let landed = swing
        .iter()
        .zip(&paths)
        .filter_map(|(&f, p)| p.last().map(|&l| (f, l)))
        .collect();
    com[0] += length * share;
    for &f in swing {
        feet[f][0] += length;
    }
    (com_path, paths, landed)
}
