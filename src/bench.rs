//! `rbdgen bench`: median time per call of every compiled function, for the
//! generated robot and the generic backend on the same model, side by side in
//! one run.

use nalgebra::DMatrix;
use rbdgen_codegen::GenericRobot;
use rbdgen_runtime::{
    ContactPartials, DynamicsError, MrneacArgs, MrneacGrad, MrneacHess, ResidualDerivatives,
};
use serde::Serialize;
use std::hint::black_box;
use std::time::{Duration, Instant};

/// The functions `rbdgen bench` times, in order.
pub const FUNCTIONS: [&str; 15] = [
    "rnea",
    "crba",
    "rnea_derivatives",
    "mrneac",
    "mrneac_grad",
    "mrneac_hess",
    "forward",
    "forward_derivatives",
    "forward_hess",
    "forward_hess_tensor",
    "forward_hess_tensor_naive",
    "impact",
    "impact_derivatives",
    "impact_hess",
    "impact_hess_tensor",
];

/// Why a benchmark could not run or report.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// No generated robot of that name.
    #[error("no generated robot named '{name}'; the robots compiled from models/ are: {known}")]
    UnknownRobot {
        /// The name given.
        name: String,
        /// The generated robots, comma-separated.
        known: String,
    },
    /// Not one of [`FUNCTIONS`].
    #[error("unknown function '{0}'; use one of {known}", known = FUNCTIONS.join(", "))]
    UnknownFunction(String),
    /// Zero samples or a zero time per sample (a median of nothing).
    #[error("{what} is 0: a median needs at least one sample of nonzero duration; give at least 1")]
    Zero {
        /// The quantity (`samples`, `sample time`).
        what: &'static str,
    },
    /// The contact set is degenerate at the benchmark state.
    #[error("{backend} backend: the benchmark state: {source}")]
    Prepare {
        /// `generated` or `generic`.
        backend: &'static str,
        /// The solver's verdict.
        source: DynamicsError,
    },
    /// A timing that is not a positive finite number (it would print as
    /// NaN or inf, or make the ratio so).
    #[error(
        "'{function}' ({backend}) timed {ns} ns per call, not a positive finite number: raise the time per sample"
    )]
    BadTiming {
        /// The function.
        function: String,
        /// The backend.
        backend: &'static str,
        /// The timing.
        ns: f64,
    },
}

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

/// Inputs and outputs of every function at one (deterministic,
/// non-trivial) state, preallocated so a call does not allocate.
pub struct Buffers {
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    lambda: Vec<f64>,
    mu: Vec<f64>,
    pi: Vec<f64>,
    out: Vec<f64>,
    m: [DMatrix<f64>; 4],
    ql: DMatrix<f64>,
    g: [Vec<f64>; 4],
    tau: Vec<f64>,
    gamma_q: Vec<f64>,
    gamma_l: Vec<f64>,
    partials: ContactPartials,
}

impl Buffers {
    /// Buffers for a robot with `n` coordinates and `r` contact rows.
    pub fn new(n: usize, r: usize) -> Buffers {
        let f = |k: usize, s: f64| {
            (0..k)
                .map(|i| s * ((i as f64 + 1.0) * 0.37).sin())
                .collect()
        };
        Buffers {
            q: f(n, 0.8),
            v: f(n, 1.3),
            a: f(n, 2.1),
            lambda: f(r, 15.0),
            mu: f(n, 0.7),
            pi: f(r, 0.4),
            out: vec![0.0; n],
            m: std::array::from_fn(|_| DMatrix::zeros(n, n)),
            ql: DMatrix::zeros(n, r),
            g: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; r]],
            tau: f(n, 3.0),
            gamma_q: f(n, 0.5),
            gamma_l: f(r, 0.05),
            partials: ContactPartials::new(n, r),
        }
    }

    /// Runs the forward dynamics and impact partials once, so the
    /// second-order functions have their state; `Err` if the contact set is
    /// degenerate at the benchmark state.
    pub fn prepare<R: ResidualDerivatives>(&mut self, robot: &mut R) -> Result<(), DynamicsError> {
        self.partials.forward(robot, &self.q, &self.v, &self.tau)?;
        self.partials.impact(robot, &self.q, &self.v)
    }
}

/// Calls `function` once on `robot`; `None` if the name is unknown.
#[inline]
pub fn call<R: ResidualDerivatives>(robot: &mut R, x: &mut Buffers, function: &str) -> Option<()> {
    let Buffers {
        q,
        v,
        a,
        lambda,
        mu,
        pi,
        out,
        m,
        ql,
        g,
        tau,
        gamma_q,
        gamma_l,
        partials,
    } = x;
    let args = MrneacArgs {
        q: black_box(q),
        v,
        a,
        lambda,
        mu,
        pi,
    };
    let [m0, m1, m2, m3] = m;
    let [gq, gv, ga, gl] = g;
    match function {
        "rnea" => robot.rnea(args.q, v, a, out),
        "crba" => robot.mass_matrix(args.q, m0.as_view_mut()),
        "rnea_derivatives" => {
            robot.rnea_derivatives(args.q, v, a, m0.as_view_mut(), m1.as_view_mut())
        }
        "mrneac" => {
            black_box(robot.mrneac(args.q, v, a, lambda, mu, pi));
        }
        "mrneac_grad" => {
            black_box(robot.mrneac_grad(
                args,
                MrneacGrad {
                    q: gq,
                    v: gv,
                    a: ga,
                    lambda: gl,
                },
            ));
        }
        "mrneac_hess" => robot.mrneac_hess(
            args,
            MrneacHess {
                qq: m0.as_view_mut(),
                qv: m1.as_view_mut(),
                vv: m2.as_view_mut(),
                qa: m3.as_view_mut(),
                qlambda: ql.as_view_mut(),
            },
        ),
        "forward" => {
            let _ = partials.dynamics.forward(robot, args.q, v, tau);
        }
        "forward_derivatives" => {
            let _ = partials.forward(robot, args.q, v, tau);
        }
        "forward_hess" => {
            let _ = partials.forward_hess(robot, gamma_q, gamma_l);
        }
        "forward_hess_tensor" => {
            let _ = partials.forward_hess_tensor(robot, gamma_q, gamma_l);
        }
        "forward_hess_tensor_naive" => {
            let _ = partials.forward_hess_tensor_naive(robot, gamma_q, gamma_l);
        }
        "impact" => {
            let _ = partials.dynamics.impact(robot, args.q, v);
        }
        "impact_derivatives" => {
            let _ = partials.impact(robot, args.q, v);
        }
        "impact_hess" => {
            let _ = partials.impact_hess(robot, gamma_q, gamma_l);
        }
        "impact_hess_tensor" => {
            let _ = partials.impact_hess_tensor(robot, gamma_q, gamma_l);
        }
        _ => return None,
    }
    black_box(&*x);
    Some(())
}

/// Times `function` on `robot` (median ns per call); `backend` names the
/// robot in errors. Fails if the function is unknown, the contact set is
/// degenerate at the benchmark state, or the timing is not a positive
/// finite number.
pub fn time_function<R: ResidualDerivatives>(
    robot: &mut R,
    backend: &'static str,
    function: &str,
    samples: usize,
    target: Duration,
) -> Result<f64, BenchError> {
    let mut x = Buffers::new(robot.nv(), robot.contact_rows());
    x.prepare(robot)
        .map_err(|source| BenchError::Prepare { backend, source })?;
    call(robot, &mut x, function)
        .ok_or_else(|| BenchError::UnknownFunction(function.to_string()))?;
    let ns = median_ns(
        || {
            call(robot, &mut x, function);
        },
        samples,
        target,
    );
    if ns.is_finite() && ns > 0.0 {
        Ok(ns)
    } else {
        Err(BenchError::BadTiming {
            function: function.to_string(),
            backend,
            ns,
        })
    }
}

/// Benchmarks the generated robot `name` and the generic backend on the same
/// model, function by function, alternating backends. `samples` and
/// `target` (the time per sample) must be nonzero; every function name is
/// checked before anything is timed.
pub fn bench(
    name: &str,
    functions: &[&str],
    samples: usize,
    target: Duration,
) -> Result<Report, BenchError> {
    if samples == 0 {
        return Err(BenchError::Zero { what: "samples" });
    }
    if target.is_zero() {
        return Err(BenchError::Zero {
            what: "sample time",
        });
    }
    if let Some(f) = functions.iter().find(|f| !FUNCTIONS.contains(f)) {
        return Err(BenchError::UnknownFunction(f.to_string()));
    }
    let shipped = crate::robots::find(name).ok_or_else(|| BenchError::UnknownRobot {
        name: name.to_string(),
        known: crate::robots::names(),
    })?;
    let mut generic = GenericRobot::new(crate::robots::model(shipped));
    generic.prepare_derivatives();
    let mut results = Vec::new();
    for &f in functions {
        let generated = with_robot!(name, |robot| time_function(
            &mut robot,
            "generated",
            f,
            samples,
            target
        ))
        .expect("every shipped model is generated")?;
        let gen_ns = time_function(&mut generic, "generic", f, samples, target)?;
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

/// A human-readable table of `report` with generic/generated ratios; each
/// column as wide as its widest entry (header or cell), so long function
/// names and large timings keep the columns aligned.
pub fn table(report: &Report) -> String {
    use std::fmt::Write;
    let header = ["function", "generated ns", "generic ns", "ratio"];
    let rows: Vec<[String; 4]> = report
        .results
        .chunks(2)
        .filter_map(|pair| match pair {
            [g, i] => Some([
                g.function.clone(),
                format!("{:.1}", g.ns),
                format!("{:.1}", i.ns),
                format!("{:.1}x", i.ns / g.ns),
            ]),
            _ => None,
        })
        .collect();
    let mut width = header.map(|h| h.chars().count());
    for row in &rows {
        for (w, cell) in width.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let [w0, w1, w2, w3] = width;
    let mut s = format!("robot {}\n", report.robot);
    let [h0, h1, h2, h3] = header;
    let _ = writeln!(s, "{h0:<w0$}  {h1:>w1$}  {h2:>w2$}  {h3:>w3$}");
    for [name, generated, generic, ratio] in &rows {
        let _ = writeln!(
            s,
            "{name:<w0$}  {generated:>w1$}  {generic:>w2$}  {ratio:>w3$}"
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::{Report, Timing, table};

    fn timing(function: &str, backend: &str, ns: f64) -> Timing {
        Timing {
            function: function.into(),
            backend: backend.into(),
            ns,
        }
    }

    #[test]
    fn the_table_stays_aligned_on_long_names_and_large_timings() {
        let long = "forward_hess_tensor_naive_with_a_much_longer_name";
        let report = Report {
            robot: "r".into(),
            results: vec![
                timing("rnea", "generated", 12.3),
                timing("rnea", "generic", 45.6),
                timing(long, "generated", 1.5e13),
                timing(long, "generic", 3.0e14),
            ],
        };
        let text = table(&report);
        let lines: Vec<&str> = text.lines().skip(1).collect();
        assert_eq!(lines.len(), 3, "{text}");
        // every line as long as the header, every column's right edge (the
        // end of each entry) at the same place
        let ends = |l: &str| -> Vec<usize> {
            let b = l.as_bytes();
            (0..b.len())
                .filter(|&k| b[k] != b' ' && (k + 1 == b.len() || b[k + 1] == b' '))
                .map(|k| k + 1)
                .collect()
        };
        let edge = |h: &str| lines[0].find(h).unwrap() + h.len();
        let header = [edge("generated ns"), edge("generic ns"), edge("ratio")];
        for l in &lines[1..] {
            assert_eq!(l.len(), lines[0].len(), "\n{text}");
            assert_eq!(ends(l)[1..], header, "\n{text}");
        }
        assert!(lines[2].starts_with(long), "{text}");
        assert!(lines[2].ends_with("20.0x"), "{text}");
    }
}
