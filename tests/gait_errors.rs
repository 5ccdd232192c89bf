//! Broken gait files (`tests/fixtures/gait_bad/`): each gets a typed
//! error naming the file, the key (the fixture's `# expect-key:` line) and
//! the line (the one marked `# <- error`) with a fix — never a panic —
//! through the library on the generated planar quadruped.

use rbdgen::ddp_gait::defaults;
use rbdgen::robots::planar_quadruped::Generated as Planar;
use rbdgen_gaits::gait_file::{self, GaitFileError, MAX_FILE_BYTES};
use std::path::{Path, PathBuf};

/// The error the library gives for `path` (parse, robot check, build).
fn error_of(path: &Path) -> GaitFileError {
    let file = match gait_file::load(path) {
        Ok(f) => f,
        Err(e) => return e,
    };
    if let Err(e) = file.expect_robot("planar_quadruped") {
        return e;
    }
    match file.build(Planar::new(), &defaults("planar_quadruped")) {
        Ok(_) => panic!("{} built", path.display()),
        Err(e) => e,
    }
}

fn fixtures() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir("tests/fixtures/gait_bad")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_broken_file_names_its_key_line_and_fix() {
    let files = fixtures();
    assert!(files.len() >= 20, "{} fixtures", files.len());
    for path in files {
        let bytes = std::fs::read(&path).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        let key = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect-key: "))
            .unwrap_or_else(|| panic!("{}: no expect-key line", path.display()))
            .split("  #")
            .next()
            .unwrap_or("")
            .to_string();
        let line = text
            .lines()
            .position(|l| l.contains("# <- error"))
            .unwrap_or_else(|| panic!("{}: no marked line", path.display()))
            + 1;
        let e = error_of(&path);
        let shown = e.to_string();
        let name = path.file_name().unwrap().to_str().unwrap();
        assert!(shown.contains(name), "{name}: {shown}");
        assert_eq!(e.line(), Some(line), "{name}: {shown}");
        if key == "(none)" {
            assert!(e.key().is_none(), "{name}: {shown}");
        } else {
            assert_eq!(e.key(), Some(key.as_str()), "{name}: {shown}");
            assert!(
                shown.contains(&format!(":{line}: {key}: ")),
                "{name}: {shown}"
            );
        }
        assert!(shown.contains("fix"), "{name}: {shown}");
    }
}

#[test]
fn misspellings_get_a_did_you_mean_and_contacts_the_known_names() {
    let shown = |f: &str| error_of(&Path::new("tests/fixtures/gait_bad").join(f)).to_string();
    assert!(shown("typo_top_key.toml").contains("did you mean `phases`"));
    assert!(shown("typo_phase_key.toml").contains("did you mean `knots`"));
    assert!(shown("unknown_warm_start.toml").contains("did you mean `pd`"));
    let c = shown("unknown_contact.toml");
    assert!(
        c.contains("`toe_xx`") && c.contains("front_foot, back_foot"),
        "{c}"
    );
    let q = shown("initial_q_size.toml");
    assert!(q.contains("5 numbers given, the robot has 7"), "{q}");
}

#[test]
fn oversized_and_non_file_inputs_are_refused_before_parsing() {
    let big = vec![b'#'; MAX_FILE_BYTES as usize + 1];
    let e = gait_file::parse_bytes(&big, Path::new("big.toml")).unwrap_err();
    assert!(matches!(e, GaitFileError::TooLarge { .. }), "{e}");
    let e = gait_file::load(Path::new("tests/fixtures/gait_bad")).unwrap_err();
    assert!(matches!(e, GaitFileError::Read { .. }), "{e}");
    let e = gait_file::load(Path::new("tests/fixtures/no_such_gait.toml")).unwrap_err();
    assert!(e.to_string().contains("no_such_gait.toml"), "{e}");
}

#[test]
#[ignore = "prints every fixture's message (cargo test -- --ignored --nocapture)"]
fn show_messages() {
    for path in fixtures() {
        println!("{}", error_of(&path));
    }
}
