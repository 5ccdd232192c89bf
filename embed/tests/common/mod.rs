//! Comparison helpers shared by the embed crate's tests.

/// Max-norm relative error `max|got - want| / max|want|` (absolute when
/// `want` is all zero).
pub fn rel_err(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len(), "length mismatch");
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let err = got
        .iter()
        .zip(want)
        .fold(0.0f64, |m, (g, w)| m.max((g - w).abs()));
    if scale > 0.0 { err / scale } else { err }
}

/// Asserts `rel_err(got, want) <= tol`, naming `what`.
#[track_caller]
pub fn check(what: &str, got: &[f64], want: &[f64], tol: f64) {
    let e = rel_err(got, want);
    assert!(
        e <= tol,
        "{what}: relative error {e:e} exceeds {tol:e}\n got  {got:?}\n want {want:?}"
    );
}
