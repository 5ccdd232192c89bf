//! `rbdgen bench`: median time per call of every compiled function, for the
//! generated robot and the generic backend on the same model, side by side in
//! one run.

use nalgebra::DMatrix;
use rbdgen_codegen::GenericRobot;
use rbdgen_runtime::{Derivatives, MrneacArgs, MrneacGrad, MrneacHess};
use serde::Serialize;
use std::hint::black_box;
use std::time::{Duration, Instant};

/// The functions `rbdgen bench` times, in order.
pub const FUNCTIONS: [&str; 6] = [
    "rnea",
    "crba",
    "rnea_derivatives",
    "mrneac",
    "mrneac_grad",
    "mrneac_hess",
];

/// One timing.
#[derive(Clone, Debug, Serialize)]
pub struct Timing {
    /// Function name.
    pub function: String,
    /// `generated` or `generic`.
    pub backend: String,
    /// Median nanoseconds per call.
    pub ns: f64,
}

/// What `rbdgen bench --json` prints.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The robot.
    pub robot: String,
    /// Every timing.
    pub results: Vec<Timing>,
}

/// Median ns per call of `f`: batches sized to ~`target` each, `samples` of them.
pub fn median_ns(mut f: impl FnMut(), samples: usize, target: Duration) -> f64 {
    // calibrate the batch size
    let mut batch = 1usize;
    loop {
        let t = Instant::now();
        for _ in 0..batch {
            f();
        }
        let e = t.elapsed();
        if e >= target / 4 || batch >= 1 << 30 {
            let per = e.as_secs_f64() / batch as f64;
            batch = ((target.as_secs_f64() / per.max(1e-10)) as usize).max(1);
            break;
        }
        batch *= 2;
    }
    let mut v: Vec<f64> = (0..samples.max(1))
        .map(|_| {
            let t = Instant::now();
            for _ in 0..batch {
                f();
            }
            t.elapsed().as_secs_f64() * 1e9 / batch as f64
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Inputs of every function at one (deterministic, non-trivial) state.
struct Inputs {
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    lambda: Vec<f64>,
    mu: Vec<f64>,
    pi: Vec<f64>,
}

impl Inputs {
    fn new(n: usize, r: usize) -> Inputs {
        let f = |k: usize, s: f64| {
            (0..k)
                .map(|i| s * ((i as f64 + 1.0) * 0.37).sin())
                .collect()
        };
        Inputs {
            q: f(n, 0.8),
            v: f(n, 1.3),
            a: f(n, 2.1),
            lambda: f(r, 15.0),
            mu: f(n, 0.7),
            pi: f(r, 0.4),
        }
    }
    fn args(&self) -> MrneacArgs<'_> {
        MrneacArgs {
            q: &self.q,
            v: &self.v,
            a: &self.a,
            lambda: &self.lambda,
            mu: &self.mu,
            pi: &self.pi,
        }
    }
}

/// Times `function` on `robot` (median ns per call).
pub fn time_function<R: Derivatives>(
    robot: &mut R,
    function: &str,
    samples: usize,
    target: Duration,
) -> Option<f64> {
    let n = robot.nv();
    let r = robot.contact_rows();
    let x = Inputs::new(n, r);
    let mut out = vec![0.0; n];
    let mut m: Vec<DMatrix<f64>> = (0..4).map(|_| DMatrix::zeros(n, n)).collect();
    let mut ql = DMatrix::zeros(n, r);
    let (mut gq, mut gv, mut ga, mut gl) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; r]);
    let ns = match function {
        "rnea" => median_ns(
            || {
                robot.rnea(black_box(&x.q), &x.v, &x.a, &mut out);
                black_box(&out);
            },
            samples,
            target,
        ),
        "crba" => median_ns(
            || {
                robot.mass_matrix(black_box(&x.q), m[0].as_view_mut());
                black_box(&m[0]);
            },
            samples,
            target,
        ),
        "rnea_derivatives" => {
            let (a, b) = m.split_at_mut(1);
            median_ns(
                || {
                    robot.rnea_derivatives(
                        black_box(&x.q),
                        &x.v,
                        &x.a,
                        a[0].as_view_mut(),
                        b[0].as_view_mut(),
                    );
                    black_box(&a[0]);
                },
                samples,
                target,
            )
        }
        "mrneac" => median_ns(
            || {
                black_box(robot.mrneac(black_box(&x.q), &x.v, &x.a, &x.lambda, &x.mu, &x.pi));
            },
            samples,
            target,
        ),
        "mrneac_grad" => median_ns(
            || {
                black_box(robot.mrneac_grad(
                    black_box(x.args()),
                    MrneacGrad {
                        q: &mut gq,
                        v: &mut gv,
                        a: &mut ga,
                        lambda: &mut gl,
                    },
                ));
            },
            samples,
            target,
        ),
        "mrneac_hess" => {
            let [m0, m1, m2, m3] = &mut m[..] else {
                unreachable!()
            };
            median_ns(
                || {
                    robot.mrneac_hess(
                        black_box(x.args()),
                        MrneacHess {
                            qq: m0.as_view_mut(),
                            qv: m1.as_view_mut(),
                            vv: m2.as_view_mut(),
                            qa: m3.as_view_mut(),
                            qlambda: ql.as_view_mut(),
                        },
                    );
                    black_box(&m0);
                },
                samples,
                target,
            )
        }
        _ => return None,
    };
    Some(ns)
}

/// Benchmarks the generated robot `name` and the generic backend on the same
/// model, function by function, alternating backends.
pub fn bench(
    name: &str,
    functions: &[&str],
    samples: usize,
    target: Duration,
) -> Result<Report, String> {
    let shipped = crate::robots::find(name).ok_or_else(|| {
        format!(
            "no generated robot named '{name}'; the robots compiled from models/ are: {}",
            crate::robots::MODELS
                .iter()
                .map(|m| m.name)
                .collect::<Vec<_>>()
                .join(", ")
        )
    })?;
    let mut generic = GenericRobot::new(crate::robots::model(shipped));
    generic.prepare_derivatives();
    let mut results = Vec::new();
    for &f in functions {
        let generated = with_robot!(name, |robot| time_function(&mut robot, f, samples, target))
            .expect("every shipped model is generated")
            .ok_or_else(|| {
                format!(
                    "unknown function '{f}'; use one of {}",
                    FUNCTIONS.join(", ")
                )
            })?;
        let gen_ns = time_function(&mut generic, f, samples, target).expect("known function");
        results.push(Timing {
            function: f.to_string(),
            backend: "generated".into(),
            ns: generated,
        });
        results.push(Timing {
            function: f.to_string(),
            backend: "generic".into(),
            ns: gen_ns,
        });
    }
    Ok(Report {
        robot: name.to_string(),
        results,
    })
}

/// A human-readable table of `report` with generic/generated ratios.
pub fn table(report: &Report) -> String {
    use std::fmt::Write;
    let mut s = format!(
        "robot {}\n{:<18} {:>14} {:>14} {:>9}\n",
        report.robot, "function", "generated ns", "generic ns", "ratio"
    );
    for pair in report.results.chunks(2) {
        if let [g, i] = pair {
            let _ = writeln!(
                s,
                "{:<18} {:>14.1} {:>14.1} {:>8.1}x",
                g.function,
                g.ns,
                i.ns,
                i.ns / g.ns
            );
        }
    }
    s
}
