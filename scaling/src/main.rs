//! The seed paper's scaling study (Fig. 2) on rbdgen's generated code: time
//! of the contact-dynamics partials of the n-link pinned pendubot (tip
//! pinned in x and z: 2 contact rows) as n grows.
//!
//! For every compiled n, at one fixed pseudo-random state `(q, v, τ)` and
//! contraction vector `γ = [γ_q̈; γ_λ]`, the median time of
//!
//! - `first_order`: `ContactPartials::forward` (`q̈, λ` and `∂(q̈, λ)/∂(q, v, τ)`);
//! - `paper`: `forward` + `forward_hess` (the contracted second order the
//!   paper's way, from one mRNEAc Hessian at `ξ = K⁻ᵀγ`);
//! - `tensor`: `forward` + `forward_hess_tensor` (the conventional route at
//!   its best: the rank-3 tensor's structurally non-zero blocks, one triangle
//!   of the symmetric ones, formed with one multi-right-hand-side KKT solve,
//!   then contracted);
//! - `tensor_naive`: `forward` + `forward_hess_tensor_naive` (the first
//!   baseline: all `(3n)²` entries, one KKT solve each);
//! - `paper_second_order_only`: `forward_hess` alone.
//!
//! The paper and tensor results are checked to agree (max relative
//! difference 1e-9) before anything is timed. Writes `scaling.csv` and
//! `scaling.svg` (log-log plot) into the output directory and prints the
//! table and the log-log slopes (least squares over n >= 5).

use plotters::prelude::*;
use rbdgen_runtime::nalgebra::DMatrix;
use rbdgen_runtime::{ContactPartials, ResidualDerivatives};
use std::hint::black_box;

mod args;
use args::{Options, StudyError, parse_args};
use std::time::{Duration, Instant};

// The generated modules' API is wider than what the study calls.
#[allow(dead_code)]
#[macro_use]
mod robots {
    include!(concat!(env!("OUT_DIR"), "/robots.rs"));
}

/// Slopes are fitted over these sizes and up (small n is dominated by
/// fixed costs).
const FIT_FROM: usize = 5;
/// Paper vs tensor: the same numbers by two algebraic routes.
const AGREE_TOL: f64 = 1e-9;

/// Batch size for `f`: the calibration of the root crate's
/// `src/bench.rs::median_ns` (doubling until a batch takes a quarter of
/// `target`, then sized to ~`target`).
fn calibrate(mut f: impl FnMut(u64) -> f64, target: Duration) -> u64 {
    let mut batch = 1u64;
    loop {
        let e = f(batch) * 1e-9 * batch as f64;
        if e >= target.as_secs_f64() / 4.0 || batch >= 1 << 30 {
            let per = e / batch as f64;
            return ((target.as_secs_f64() / per.max(1e-10)) as u64).max(1);
        }
        batch *= 2;
    }
}

/// The median (the shared `rbdgen_runtime::util::median`; NaN if no
/// sample, which the sampling loop never produces).
fn median(mut v: Vec<f64>) -> f64 {
    rbdgen_runtime::util::median(&mut v).unwrap_or(f64::NAN)
}

/// SplitMix64: a deterministic state for every n (the shared copy).
use rbdgen_runtime::util::SplitMix64 as Rng;

/// One row of the study (median ns per call).
struct Row {
    n: usize,
    first_order: f64,
    paper: f64,
    tensor: f64,
    tensor_naive: f64,
    paper_second_order_only: f64,
    /// Max relative difference paper vs tensor over the four Hessian blocks.
    agreement: f64,
}

fn hess_blocks(p: &ContactPartials) -> [DMatrix<f64>; 4] {
    [
        p.hess_qq.clone(),
        p.hess_qv.clone(),
        p.hess_vv.clone(),
        p.hess_qtau.clone(),
    ]
}

/// Max over blocks of `max|a - b| / max(max|a|, max|b|)`.
fn max_rel_diff(a: &[DMatrix<f64>; 4], b: &[DMatrix<f64>; 4]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(a, b)| {
            let scale = a.amax().max(b.amax());
            if scale == 0.0 {
                0.0
            } else {
                (a - b).amax() / scale
            }
        })
        .fold(0.0, f64::max)
}

/// What is timed, in the order of the CSV columns.
const KINDS: usize = 5;

/// One robot at its study state, ready to time.
struct Case<R> {
    robot: R,
    p: ContactPartials,
    q: Vec<f64>,
    v: Vec<f64>,
    tau: Vec<f64>,
    gq: Vec<f64>,
    gl: Vec<f64>,
}

/// A [`Case`] of any size, behind one type.
trait Timed {
    /// Link count.
    fn n(&self) -> usize;
    /// Runs `kind` (index into [`COLUMNS`]) `iters` times; ns per call.
    fn batch(&mut self, kind: usize, iters: u64) -> f64;
}

impl<R: ResidualDerivatives> Case<R> {
    /// The study state of `robot`, after checking that the paper's way and
    /// the tensor agree there; returns the case and the max relative
    /// difference.
    fn new(mut robot: R) -> Result<(Self, f64), StudyError> {
        let (n, r) = (robot.nv(), robot.contact_rows());
        let mut rng = Rng(0x5eed_0000 + n as u64);
        let q = rng.vec(n, -0.6, 0.6);
        let v = rng.vec(n, -1.0, 1.0);
        let tau = rng.vec(n, -5.0, 5.0);
        let gq = rng.vec(n, -1.0, 1.0);
        let gl = rng.vec(r, -0.1, 0.1);
        let mut p = ContactPartials::for_robot(&robot);
        let study = |message: String| StudyError::Study { n, message };
        p.forward(&mut robot, &q, &v, &tau)
            .map_err(|e| study(format!("forward dynamics at the study state: {e}")))?;
        p.forward_hess(&mut robot, &gq, &gl)
            .map_err(|e| study(e.to_string()))?;
        let paper = hess_blocks(&p);
        p.forward_hess_tensor(&mut robot, &gq, &gl)
            .map_err(|e| study(e.to_string()))?;
        let tensor = hess_blocks(&p);
        let agreement = max_rel_diff(&paper, &tensor);
        if agreement.is_nan() || agreement > AGREE_TOL {
            return Err(study(format!(
                "paper and tensor second order disagree: max relative difference \
                 {agreement:.3e} > {AGREE_TOL:.0e}"
            )));
        }
        Ok((
            Case {
                robot,
                p,
                q,
                v,
                tau,
                gq,
                gl,
            },
            agreement,
        ))
    }
}

impl<R: ResidualDerivatives> Timed for Case<R> {
    fn n(&self) -> usize {
        self.q.len()
    }

    fn batch(&mut self, kind: usize, iters: u64) -> f64 {
        let Case {
            robot,
            p,
            q,
            v,
            tau,
            gq,
            gl,
        } = self;
        // every kind runs `forward` at the same state (or none), so the state
        // `forward_hess` alone relies on is always the study state
        let t = Instant::now();
        for _ in 0..iters {
            match kind {
                0 => {
                    p.forward(robot, black_box(q), v, tau).unwrap();
                    black_box(&p.dqdd_dq);
                }
                1 => {
                    p.forward(robot, black_box(q), v, tau).unwrap();
                    p.forward_hess(robot, black_box(gq), gl).unwrap();
                    black_box(&p.hess_qq);
                }
                2 => {
                    p.forward(robot, black_box(q), v, tau).unwrap();
                    p.forward_hess_tensor(robot, black_box(gq), gl).unwrap();
                    black_box(&p.hess_qq);
                }
                3 => {
                    p.forward(robot, black_box(q), v, tau).unwrap();
                    p.forward_hess_tensor_naive(robot, black_box(gq), gl)
                        .unwrap();
                    black_box(&p.hess_qq);
                }
                _ => {
                    p.forward_hess(robot, black_box(gq), gl).unwrap();
                    black_box(&p.hess_qq);
                }
            }
        }
        t.elapsed().as_secs_f64() * 1e9 / iters as f64
    }
}

/// Times every kind on every case. Each (n, kind) gets its batch size once,
/// then the `samples` batches are interleaved over rounds (one batch of every
/// (n, kind) per round), so a slow phase of the machine (another process on
/// the cores) spreads over all cells instead of spoiling a few; the median
/// batch is reported.
fn time_all(cases: &mut [(Box<dyn Timed>, f64)], o: &Options) -> Vec<Row> {
    let sizes: Vec<[u64; KINDS]> = cases
        .iter_mut()
        .map(|(c, _)| std::array::from_fn(|k| calibrate(|it| c.batch(k, it), o.batch)))
        .collect();
    let mut samples = vec![[(); KINDS].map(|_| Vec::with_capacity(o.samples)); cases.len()];
    for round in 0..o.samples {
        for ((c, _), (size, out)) in cases.iter_mut().zip(sizes.iter().zip(&mut samples)) {
            for k in 0..KINDS {
                out[k].push(c.batch(k, size[k]));
            }
        }
        if (round + 1) % 10 == 0 || round + 1 == o.samples {
            eprintln!("  round {}/{}", round + 1, o.samples);
        }
    }
    cases
        .iter()
        .zip(samples)
        .map(|((c, agreement), s)| {
            let [a, b, t, tn, h] = s.map(median);
            Row {
                n: c.n(),
                first_order: a,
                paper: b,
                tensor: t,
                tensor_naive: tn,
                paper_second_order_only: h,
                agreement: *agreement,
            }
        })
        .collect()
}

/// Least-squares slope of `ln t` against `ln n` over `n >= FIT_FROM`.
fn slope(rows: &[Row], col: impl Fn(&Row) -> f64) -> Option<f64> {
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.n >= FIT_FROM)
        .map(|r| ((r.n as f64).ln(), col(r).ln()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let k = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / k,
        pts.iter().map(|p| p.1).sum::<f64>() / k,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

type Column = (&'static str, &'static str, fn(&Row) -> f64, RGBColor);

const COLUMNS: [Column; 5] = [
    (
        "first_order_ns",
        "first order (forward)",
        |r| r.first_order,
        RGBColor(0x1f, 0x77, 0xb4),
    ),
    (
        "paper_ns",
        "paper: forward + forward_hess",
        |r| r.paper,
        RGBColor(0x2c, 0xa0, 0x2c),
    ),
    (
        "tensor_ns",
        "tensor: forward + forward_hess_tensor",
        |r| r.tensor,
        RGBColor(0xd6, 0x27, 0x28),
    ),
    (
        "tensor_naive_ns",
        "tensor, unstructured: forward + forward_hess_tensor_naive",
        |r| r.tensor_naive,
        RGBColor(0xff, 0x7f, 0x0e),
    ),
    (
        "paper_second_order_only_ns",
        "paper second order alone (forward_hess)",
        |r| r.paper_second_order_only,
        RGBColor(0x99, 0x99, 0x99),
    ),
];

fn fmt_slope(s: Option<f64>) -> String {
    s.map_or("n/a".into(), |s| format!("{s:.2}"))
}

fn write_csv(path: &std::path::Path, rows: &[Row]) -> std::io::Result<()> {
    let mut s = String::from("n");
    for c in &COLUMNS {
        s.push(',');
        s.push_str(c.0);
    }
    s.push('\n');
    for r in rows {
        s.push_str(&r.n.to_string());
        for c in &COLUMNS {
            s.push_str(&format!(",{:.1}", (c.2)(r)));
        }
        s.push('\n');
    }
    std::fs::write(path, s)
}

fn plot(path: &std::path::Path, rows: &[Row], slopes: &[Option<f64>]) -> Result<(), StudyError> {
    let e = |e: &dyn std::fmt::Display| StudyError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let root = SVGBackend::new(path, (900, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let xs = rows.iter().map(|r| r.n as f64);
    let (xmin, xmax) = (
        xs.clone().fold(f64::INFINITY, f64::min),
        xs.fold(0.0, f64::max),
    );
    let ys = rows.iter().flat_map(|r| COLUMNS.iter().map(|c| (c.2)(r)));
    let (ymin, ymax) = (
        ys.clone().fold(f64::INFINITY, f64::min),
        ys.fold(0.0, f64::max),
    );
    let to_us = 1e-3;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "n-link pinned pendubot: contact-dynamics partials (rbdgen, generated code)",
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (xmin / 1.1..xmax * 1.1)
                .log_scale()
                .with_key_points(rows.iter().map(|r| r.n as f64).collect()),
            (ymin * to_us / 1.5..ymax * to_us * 1.5).log_scale(),
        )
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("n (links = DoF)")
        .y_desc("median time per call (µs)")
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| {
            if *y >= 1.0 {
                format!("{y:.0}")
            } else {
                format!("{y:.2}")
            }
        })
        .draw()
        .map_err(|x| e(&x))?;
    for (c, s) in COLUMNS.iter().zip(slopes) {
        let color = c.3;
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .map(|r| (r.n as f64, (c.2)(r) * to_us))
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
            .map_err(|x| e(&x))?
            .label(format!("{}  (slope {})", c.1, fmt_slope(*s)))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
            .map_err(|x| e(&x))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

fn run() -> Result<(), StudyError> {
    let o = parse_args()?;
    eprintln!(
        "timing n = {:?}: {} interleaved batches of ~{} ms per measurement, median reported",
        o.ns,
        o.samples,
        o.batch.as_secs_f64() * 1e3
    );
    let mut cases: Vec<(Box<dyn Timed>, f64)> = Vec::new();
    for &n in &o.ns {
        let (case, agreement) = with_pendubot!(n, |robot| Case::new(robot)
            .map(|(c, a)| (Box::new(c) as Box<dyn Timed>, a)))
        .expect("--n was checked against the compiled sizes")?;
        eprintln!("  n = {n:2}: paper == tensor (max relative difference {agreement:.1e})");
        cases.push((case, agreement));
    }
    let rows = time_all(&mut cases, &o);

    println!();
    println!(
        "{:>4} {:>14} {:>14} {:>14} {:>14} {:>16} {:>13} {:>13} {:>11}",
        "n",
        "first_order_ns",
        "paper_ns",
        "tensor_ns",
        "naive_ns",
        "paper_2nd_only",
        "tensor/paper",
        "paper/first",
        "max_rel_dif"
    );
    for r in &rows {
        println!(
            "{:>4} {:>14.0} {:>14.0} {:>14.0} {:>14.0} {:>16.0} {:>13.2} {:>13.2} {:>11.1e}",
            r.n,
            r.first_order,
            r.paper,
            r.tensor,
            r.tensor_naive,
            r.paper_second_order_only,
            r.tensor / r.paper,
            r.paper / r.first_order,
            r.agreement
        );
    }
    let slopes: Vec<Option<f64>> = COLUMNS.iter().map(|c| slope(&rows, c.2)).collect();
    println!();
    println!("log-log slopes (least squares of ln t vs ln n over n >= {FIT_FROM}):");
    for (c, s) in COLUMNS.iter().zip(&slopes) {
        println!("  {:28} {}", c.0, fmt_slope(*s));
    }

    std::fs::create_dir_all(&o.out_dir).map_err(|source| StudyError::Io {
        what: "create",
        path: o.out_dir.clone(),
        source,
    })?;
    let csv = o.out_dir.join("scaling.csv");
    write_csv(&csv, &rows).map_err(|source| StudyError::Io {
        what: "write",
        path: csv.clone(),
        source,
    })?;
    let svg = o.out_dir.join("scaling.svg");
    plot(&svg, &rows, &slopes)?;
    println!();
    println!("wrote {}", csv.display());
    println!("wrote {}", svg.display());
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("rbdgen-scaling: {e}");
        std::process::exit(1);
    }
}
