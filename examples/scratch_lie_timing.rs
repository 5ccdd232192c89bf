use rbdgen::robots::anymal::Generated;
use rbdgen_ddp::{EulerStep, Integrator};
use rbdgen_runtime::Robot;
use std::time::Instant;
fn main() {
    let mut r = Generated::new();
    let n = r.nv();
    let nc = r.contact_rows();
    let act: Vec<usize> = (6..n).collect();
    let x: Vec<f64> = (0..2 * n).map(|i| 0.01 * (i as f64).sin()).collect();
    let u = vec![1.0; n - 6];
    let g: Vec<f64> = (0..2 * n).map(|i| (i as f64).cos()).collect();
    let gl = vec![0.01; nc];
    for integ in [Integrator::SymplecticEuler, Integrator::SymplecticSe3] {
        let mut s = EulerStep::with_integrator(n, nc, &act, 0.01, integ);
        let reps = 2000;
        let t = Instant::now();
        for _ in 0..reps {
            s.step(&mut r, &x, &u).unwrap();
        }
        let t1 = t.elapsed().as_secs_f64() / reps as f64;
        let t = Instant::now();
        for _ in 0..reps {
            s.second_order(&mut r, &g, &gl).unwrap();
        }
        let t2 = t.elapsed().as_secs_f64() / reps as f64;
        println!(
            "{integ:?}: step {:.1} us, second_order {:.1} us",
            t1 * 1e6,
            t2 * 1e6
        );
    }
}
