//! Broken gait files (`tests/fixtures/gait_bad/`): each gets a typed
//! error naming the file, the key (the fixture's `# expect-key:` line) and
//! the line (the one marked `# <- error`) with a fix, and the text of its
//! `# expect-message:` line if it has one — never a panic — through the
//! library on the generated planar quadruped.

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
    match file.build(
        rbdgen_testkit::generic_robot("planar_quadruped"),
        &defaults("planar_quadruped"),
    ) {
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
    rbdgen_testkit::at_repo_root();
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
        if let Some(m) = text
            .lines()
            .find_map(|l| l.strip_prefix("# expect-message: "))
        {
            assert!(shown.contains(m.trim()), "{name}: `{m}` not in: {shown}");
        }
    }
}

#[test]
fn misspellings_get_a_did_you_mean_and_contacts_the_known_names() {
    rbdgen_testkit::at_repo_root();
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
    rbdgen_testkit::at_repo_root();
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
    rbdgen_testkit::at_repo_root();
    for path in fixtures() {
        println!("{}", error_of(&path));
    }
}

#[test]
fn megabyte_deep_headers_keys_and_arrays_are_refused_by_the_pre_scan() {
    rbdgen_testkit::at_repo_root();
    let deep = |n: usize| vec!["a"; n].join(".");
    let n = 500_000;
    for (text, line) in [
        (format!("format = 1\n[{}]\nb = 1\n", deep(n)), 2),
        (format!("format = 1\n[[{}]]\n", deep(n)), 2),
        (format!("format = 1\n\n{} = 1\n", deep(n)), 3),
        (format!("x = {{ {} = 1 }}\n", deep(n)), 1),
        (format!("x = {}1{}\n", "[".repeat(n), "]".repeat(n)), 1),
        (format!("x = {}\n", "{ a = ".repeat(n / 4)), 1),
    ] {
        assert!(text.len() as u64 <= MAX_FILE_BYTES);
        let e = gait_file::parse(&text, Path::new("deep.toml")).unwrap_err();
        let shown = e.to_string();
        assert!(
            shown.starts_with(&format!("deep.toml:{line}: "))
                && shown.contains("over the limit of 16 (MAX_NESTING)")
                && shown.len() < 600,
            "{}",
            &shown[..shown.len().min(600)]
        );
    }
}

#[test]
fn solve_start_failures_name_the_file_phase_and_keys() {
    rbdgen_testkit::at_repo_root();
    // a stiff Baumgarte stabilization on a coarse step: the rollout of the
    // zero warm start diverges (every number within its range)
    let text = r#"format = 1
robot = "planar_quadruped"
[initial]
q = [0.0, -0.1485, -0.1257, 1.0996, -2.1991, 0.7854, -2.042]
[costs.control]
weight = 0.02
[[phases]]
name = "stance"
contacts = ["back_foot", "front_foot"]
knots = 200
h = 0.1
baumgarte = [1e6, 1e6]
"#;
    let file = gait_file::parse(text, Path::new("diverges.toml")).unwrap();
    let problem = file
        .build(
            rbdgen_testkit::generic_robot("planar_quadruped"),
            &defaults("planar_quadruped"),
        )
        .unwrap_or_else(|e| panic!("{e}"));
    let e = problem.solver().map(|_| ()).map_err(|e| e.to_string());
    let shown = e.expect_err("the start fails");
    assert!(
        shown.starts_with("diverges.toml:11: phases[0]: the initial rollout")
            && shown.contains("fails in phase 0 ('stance')")
            && shown.contains("fix: check phases[0].h"),
        "{shown}"
    );
}

/// What `rbdgen ddp --robot NAME --gait` passes: the URDF's effort limits.
fn defaults(robot: &str) -> rbdgen_gaits::gait_file::Defaults {
    rbdgen_gaits::gait_file::Defaults {
        effort_limits: rbdgen_testkit::effort_limits(&rbdgen_testkit::model(robot)),
    }
}

/// A coordinate a by-name `initial.q` leaves out keeps its default (0);
/// where the URDF's limits exclude it, the error says it was not given
/// (on a planar quadruped whose `back_knee` limits are `[-2.8, -0.1]`).
#[test]
fn an_unlisted_coordinate_outside_its_limits_is_named_as_not_given() {
    rbdgen_testkit::at_repo_root();
    let mut model = rbdgen_testkit::model("planar_quadruped");
    let knee = model
        .bodies
        .iter()
        .position(|b| b.joint_name == "back_knee")
        .expect("the planar quadruped has a back_knee");
    model.bodies[knee].limits = Some([-2.8, -0.1]);
    let path = Path::new("tests/fixtures/gait_bad/initial_q_beyond_limit.toml");
    let text = std::fs::read_to_string(path).unwrap();
    // the fixture's own mistake mended: only back_knee (not listed) is wrong
    let mended = text.replace("front_knee = 0.5", "front_knee = -0.5");
    let dir = std::env::temp_dir().join(format!("rbdgen-unlisted-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("unlisted.toml");
    std::fs::write(&file, mended).unwrap();
    let gait = gait_file::load(&file).unwrap_or_else(|e| panic!("{e}"));
    let robot = rbdgen_codegen::GenericRobot::new(model);
    let e = match gait.build(robot, &defaults("planar_quadruped")) {
        Ok(_) => panic!("a default outside the limits built"),
        Err(e) => e.to_string(),
    };
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        e.contains("back_knee is not given, so it keeps its default 0")
            && e.contains("[-2.8, -0.1]")
            && e.contains("initial.q"),
        "{e}"
    );
}
