//! Broken state files (`tests/fixtures/state_bad/NAME.json`): each gets the
//! exact message of `NAME.expect` (file, line, key, coordinate and fix),
//! never a panic and never a number; good files read by name.

use rbdgen_gaits::state_file::{self, MAX_STATE_ENTRIES, StateProblem};
use std::path::{Path, PathBuf};

const COORDS: [&str; 3] = ["root_z", "hip", "knee"];

fn fixtures() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir("tests/fixtures/state_bad")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_broken_state_file_gets_its_message() {
    let files = fixtures();
    assert!(files.len() >= 15, "{} fixtures", files.len());
    for path in files {
        let expect = std::fs::read_to_string(path.with_extension("expect"))
            .unwrap_or_else(|e| panic!("{}: no .expect ({e})", path.display()));
        let e = state_file::read(&path, &COORDS).unwrap_err();
        assert_eq!(e.to_string(), expect.trim_end(), "{}", path.display());
        assert_eq!(e.file, path);
    }
}

#[test]
fn states_read_by_name_velocities_default_to_zero() {
    let f = Path::new("x.json");
    let x = state_file::parse(
        r#"{"q": {"knee": 3, "root_z": 1, "hip": 2.5}, "v": {"hip": -3}}"#,
        &COORDS,
        f,
    )
    .unwrap();
    assert_eq!(x, [1.0, 2.5, 3.0, 0.0, -3.0, 0.0]);
    let standing = Path::new("data/anymal.standing.json");
    let coords = [
        "root_x", "root_y", "root_z", "root_rz", "root_ry", "root_rx",
    ];
    let mut names: Vec<String> = coords.iter().map(|c| c.to_string()).collect();
    for leg in ["LF", "RF", "LH", "RH"] {
        for j in ["HAA", "HFE", "KFE"] {
            names.push(format!("{leg}_{j}"));
        }
    }
    let x = state_file::read(standing, &names).unwrap();
    assert_eq!(x[2], 0.4792);
}

#[test]
fn oversized_inputs_and_non_files_are_refused() {
    let e = state_file::read(Path::new("tests/fixtures/state_bad"), &COORDS).unwrap_err();
    assert!(matches!(e.problem, StateProblem::TooLarge { .. }), "{e}");
    let e = state_file::read(Path::new("tests/fixtures/no_such.json"), &COORDS).unwrap_err();
    assert!(matches!(e.problem, StateProblem::Read(_)), "{e}");
    assert!(e.to_string().contains("no_such.json"), "{e}");
    let many: Vec<String> = (0..=MAX_STATE_ENTRIES).map(|i| format!("c{i}")).collect();
    let body: Vec<String> = many.iter().map(|c| format!("\"{c}\": 0")).collect();
    let text = format!("{{\"q\": {{{}}}}}", body.join(", "));
    let e = state_file::parse(&text, &many, Path::new("big.json")).unwrap_err();
    assert!(matches!(e.problem, StateProblem::TooMany { .. }), "{e}");
}

#[test]
#[ignore = "prints every fixture's message (cargo test -- --ignored --nocapture)"]
fn show_messages() {
    for path in fixtures() {
        println!("{}", state_file::read(&path, &COORDS).unwrap_err());
    }
}
