//! The inspect/evaluate commands (`info`, `eval`, `gen`, `bench`,
//! `pendubot`) under hostile input, data-driven: each case is the
//! arguments, the input it is fed and the message it must produce. Every
//! run must end without a panic, and a successful one must print only
//! finite numbers (no `null`, `NaN` or `inf`).

mod common;

use serde_json::Value;
use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

/// A scratch directory of this test process, removed on drop.
struct Scratch(PathBuf);

impl Scratch {
    fn new(tag: &str) -> Scratch {
        let dir = std::env::temp_dir().join(format!("rbdgen-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }
    fn file(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs the binary from the repository root, feeding `stdin`.
fn run(args: &[&str], stdin: &[u8]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_rbdgen"))
        .args(args)
        .current_dir(common::root())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run rbdgen");
    let mut input = child.stdin.take().unwrap();
    // the command may refuse before reading standard input
    let _ = input.write_all(stdin);
    drop(input);
    child.wait_with_output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Every number of a JSON value with its path.
fn numbers(v: &Value, path: &str, out: &mut Vec<(String, f64)>) {
    match v {
        Value::Number(n) => out.push((path.to_string(), n.as_f64().unwrap())),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| numbers(x, &format!("{path}[{i}]"), out)),
        Value::Object(o) => o
            .iter()
            .for_each(|(k, x)| numbers(x, &format!("{path}.{k}"), out)),
        _ => {}
    }
}

/// What every run must satisfy: no panic, a normal exit code, and on
/// success only finite numbers on standard output.
fn check_sane(what: &str, o: &Output) {
    let (out, err) = (text(&o.stdout), text(&o.stderr));
    assert!(!err.contains("panicked"), "{what}: panicked:\n{err}");
    let code = o.status.code();
    assert!(
        matches!(code, Some(0..=2)),
        "{what}: exit {:?} (a crash or abort), stderr:\n{err}",
        o.status
    );
    if o.status.success() {
        let tokens = out.split(|c: char| !c.is_alphanumeric() && c != '_');
        for t in tokens {
            assert!(
                !["null", "NaN", "inf", "Infinity"].contains(&t),
                "{what}: exit 0 but the output contains {t:?}:\n{}",
                &out[..out.len().min(2000)]
            );
        }
        if out.trim_start().starts_with('{') {
            let v: Value = serde_json::from_str(&out)
                .unwrap_or_else(|e| panic!("{what}: output is not JSON: {e}"));
            let mut nums = Vec::new();
            numbers(&v, "", &mut nums);
            if let Some((p, x)) = nums.iter().find(|(_, x)| !x.is_finite()) {
                panic!("{what}: {p} = {x}");
            }
        }
    }
}

/// The expected outcome of one case.
enum Expect {
    /// Exit 0.
    Ok,
    /// A nonzero exit, nothing on standard output, and standard error
    /// containing every one of these.
    Fail(&'static [&'static str]),
}

/// One hostile-input case: `{state}` in `args` is replaced by the path of
/// a file holding `state`; `stdin` is fed to standard input.
struct Case {
    args: &'static [&'static str],
    state: &'static [u8],
    stdin: &'static [u8],
    expect: Expect,
}

const fn case(args: &'static [&'static str], state: &'static [u8], expect: Expect) -> Case {
    Case {
        args,
        state,
        stdin: b"",
        expect,
    }
}

fn run_cases(tag: &str, cases: &[Case]) {
    let dir = Scratch::new(tag);
    let mut failures = Vec::new();
    for (k, c) in cases.iter().enumerate() {
        let state = dir.file(&format!("state{k}.json"), c.state);
        let args: Vec<String> = c
            .args
            .iter()
            .map(|a| a.replace("{state}", state.to_str().unwrap()))
            .collect();
        let argv: Vec<&str> = args.iter().map(String::as_str).collect();
        let what = format!(
            "case {k}: rbdgen {} <<< {:?}",
            argv.join(" "),
            text(&c.state[..c.state.len().min(80)])
        );
        let o = run(&argv, c.stdin);
        check_sane(&what, &o);
        let err = text(&o.stderr);
        match c.expect {
            Expect::Ok => {
                if !o.status.success() {
                    failures.push(format!("{what}: expected success, got:\n{err}"));
                }
            }
            Expect::Fail(needles) => {
                if o.status.success() {
                    failures.push(format!("{what}: expected a failure, got exit 0"));
                } else if !o.stdout.is_empty() {
                    failures.push(format!(
                        "{what}: failed but printed on stdout: {}",
                        text(&o.stdout[..o.stdout.len().min(200)])
                    ));
                }
                for n in needles {
                    if !err.contains(n) {
                        failures.push(format!("{what}: stderr lacks {n:?}:\n{err}"));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

const MC: &str = "models/mini_cheetah.urdf";
const PQ: &str = "models/planar_quadruped.urdf";

/// D3: finite but extreme input whose results overflow is an error naming
/// the quantity (both backends), never `null` with exit 0.
#[test]
fn eval_overflow_is_an_error_naming_the_quantity() {
    let l12 = format!("[{}]", ["1e308"; 12].join(","));
    let states = [
        (r#"{"v":{"root_x":1e154}}"#.to_string(), Some("v")),
        (r#"{"v":{"root_rx":1e200}}"#.to_string(), Some("v")),
        (r#"{"a":{"root_x":1e308}}"#.to_string(), Some("a")),
        (r#"{"mu":{"root_x":1e308}}"#.to_string(), Some("mu")),
        (format!(r#"{{"lambda":{l12}}}"#), Some("lambda")),
        (format!(r#"{{"pi":{l12}}}"#), Some("pi")),
        (
            r#"{"gamma":{"qdd":{"root_x":1e308}}}"#.to_string(),
            Some("gamma"),
        ),
        (format!(r#"{{"gamma":{{"lambda":{l12}}}}}"#), Some("gamma")),
        (r#"{"q":{"root_x":1e308}}"#.to_string(), Some("q")),
        (r#"{"tau":{"root_x":1e308}}"#.to_string(), Some("tau")),
        // finite results: must still succeed
        (r#"{"q":{"root_rz":1e308}}"#.to_string(), None),
        (r#"{"v":{"root_x":1e100}}"#.to_string(), None),
    ];
    let dir = Scratch::new("overflow");
    let mut failures = Vec::new();
    for (k, (state, input)) in states.iter().enumerate() {
        let f = dir.file(&format!("s{k}.json"), state.as_bytes());
        for backend in [&["--robot", "mini_cheetah"][..], &[MC][..]] {
            let mut args = vec!["eval"];
            args.extend_from_slice(backend);
            args.extend(["--input", f.to_str().unwrap()]);
            let what = format!("rbdgen {} <<< {state}", args.join(" "));
            let o = run(&args, b"");
            check_sane(&what, &o);
            let err = text(&o.stderr);
            match input {
                Some(name) => {
                    let ok = !o.status.success()
                        && o.stdout.is_empty()
                        && (err.contains("is not finite (overflow)")
                            || err.contains("is beyond what f64 resolves"))
                        && err.contains(&format!("|{name}"));
                    if !ok {
                        failures.push(format!(
                            "{what}: expected an overflow error naming the output and |{name}|, got exit {:?}:\n{err}",
                            o.status.code()
                        ));
                    }
                }
                None => {
                    if !o.status.success() {
                        failures.push(format!("{what}: expected success:\n{err}"));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

/// D5: 100 000 contacts are refused at once, naming the limit (the
/// generated robot aborted on a 720 GB allocation, the generic backend ran
/// past 20 s).
#[test]
fn eval_refuses_100000_contacts_at_once() {
    let dir = Scratch::new("contacts");
    let contact = r#"{"link":"toe_fr"}"#;
    let state = format!(r#"{{"contacts":[{}]}}"#, vec![contact; 100_000].join(","));
    let f = dir.file("c.json", state.as_bytes());
    for backend in [&["--robot", "mini_cheetah"][..], &[MC][..]] {
        let mut args = vec!["eval"];
        args.extend_from_slice(backend);
        args.extend(["--input", f.to_str().unwrap()]);
        let o = run(&args, b"");
        check_sane(&args.join(" "), &o);
        let err = text(&o.stderr);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(
            err.contains("100000 contacts") && err.contains("at most"),
            "{args:?}: {err}"
        );
    }
    // more contact rows than coordinates can never be independent
    let state = format!(r#"{{"contacts":[{}]}}"#, [contact; 7].join(","));
    let f = dir.file("c7.json", state.as_bytes());
    let o = run(&["eval", MC, "--input", f.to_str().unwrap()], b"");
    check_sane("7 contacts", &o);
    let err = text(&o.stderr);
    assert!(
        !o.status.success() && err.contains("21 rows") && err.contains("18 coordinates"),
        "{err}"
    );
}

/// D11: the state is an object keyed by name, never read by position; a
/// key given twice is refused, naming it.
#[test]
fn eval_refuses_positional_state_and_repeated_keys() {
    use Expect::Fail;
    run_cases(
        "shape",
        &[
            case(
                &["eval", PQ, "--input", "{state}"],
                br#"[{"root_x": 1.0}]"#,
                Fail(&["is a JSON array", "an object keyed by"]),
            ),
            case(
                &["eval", "--robot", "planar_quadruped", "--input", "{state}"],
                br#"[{}, {}, {}, {}, {}]"#,
                Fail(&["is a JSON array"]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                br#"{"contacts": [["front_shank", [0, 0, 0], "xz"]]}"#,
                Fail(&["contacts[0]", "is a JSON array", "\"link\""]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                br#"{"gamma": [{"root_x": 1.0}]}"#,
                Fail(&["gamma", "is a JSON array"]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                br#"{"q": {"front_hip": 0.1, "front_hip": 0.2}}"#,
                Fail(&["\"q\"", "'front_hip' twice", "line 1"]),
            ),
            case(
                &["eval", "--robot", "planar_quadruped", "--input", "{state}"],
                br#"{"q": {}, "gamma": {"qdd": {"root_x": 1, "root_x": 1}}}"#,
                Fail(&["\"gamma.qdd\"", "'root_x' twice"]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                br#"{"v": {}, "v": {}}"#,
                Fail(&["'v' twice"]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                br#"{"q": {"no_such_joint": 1.0}}"#,
                Fail(&["no_such_joint", "coordinates are"]),
            ),
        ],
    );
}

/// D11: every enumerated option lists its values in `--help`.
#[test]
fn enumerated_options_list_their_values_in_help() {
    for (cmd, needles) in [
        (
            "info",
            &["possible values: fixed, planar, floating", "reject"][..],
        ),
        ("eval", &["fixed, planar, floating", "independent"][..]),
        ("gen", &["fixed, planar, floating", "independent"][..]),
        (
            "bench",
            &["possible values: rnea, crba,", "impact_hess"][..],
        ),
    ] {
        let o = run(&[cmd, "--help"], b"");
        assert!(o.status.success());
        let s = text(&o.stdout);
        for n in needles {
            assert!(s.contains(n), "`rbdgen {cmd} --help` lacks {n:?}:\n{s}");
        }
    }
}

/// D11: `bench` with zero samples or zero time per sample is refused
/// (it used to run and could print NaN ratios).
#[test]
fn bench_refuses_zero_counts() {
    use Expect::Fail;
    run_cases(
        "bench0",
        &[
            case(
                &["bench", "--robot", "pendubot_4", "--samples", "0"],
                b"",
                Fail(&["--samples", "0"]),
            ),
            case(
                &["bench", "--robot", "pendubot_4", "--sample-ms", "0"],
                b"",
                Fail(&["--sample-ms", "0"]),
            ),
            case(
                &["bench", "--robot", "pendubot_4", "--samples", "-1"],
                b"",
                Fail(&["--samples"]),
            ),
            case(
                &["bench", "--robot", "pendubot_4", "--samples", "100000000"],
                b"",
                Fail(&["--samples"]),
            ),
            case(
                &["bench", "--robot", "pendubot_4", "--function", "nope"],
                b"",
                Fail(&["nope", "rnea"]),
            ),
            case(
                &["bench", "--robot", "no_robot", "--function", "rnea"],
                b"",
                Fail(&["no_robot", "mini_cheetah"]),
            ),
        ],
    );
}

/// Sizes the input can ask for are bounded before anything is read in
/// full: the state file, URDF and sidecar files, `pendubot N`.
#[test]
fn input_sizes_are_bounded() {
    let dir = Scratch::new("sizes");
    // a valid state padded past the limit
    let mut big = vec![b' '; 5 << 20];
    big.extend_from_slice(b"{}");
    let state = dir.file("big.json", &big);
    let o = run(&["eval", PQ, "--input", state.to_str().unwrap()], b"");
    check_sane("big state", &o);
    let err = text(&o.stderr);
    assert!(
        !o.status.success() && err.contains("MiB") && err.contains("big.json"),
        "{err}"
    );
    // the same through standard input
    let o = run(&["eval", PQ, "--input", "-"], &big);
    check_sane("big stdin", &o);
    assert!(
        !o.status.success() && text(&o.stderr).contains("standard input"),
        "{}",
        text(&o.stderr)
    );
    // a URDF past the limit (sparse: no disk is used)
    let urdf = dir.0.join("huge.urdf");
    std::fs::File::create(&urdf)
        .unwrap()
        .set_len(65 << 20)
        .unwrap();
    for cmd in ["info", "gen"] {
        let o = run(&[cmd, urdf.to_str().unwrap()], b"");
        check_sane(cmd, &o);
        let err = text(&o.stderr);
        assert!(
            !o.status.success() && err.contains("huge.urdf") && err.contains("64 MiB"),
            "{cmd}: {err}"
        );
    }
    // a sidecar past the limit, beside the URDF or given
    let pq = std::fs::read(common::repo(PQ)).unwrap();
    let u = dir.file("pq.urdf", &pq);
    let side = dir.0.join("pq.toml");
    std::fs::File::create(&side)
        .unwrap()
        .set_len(2 << 20)
        .unwrap();
    let o = run(&["info", u.to_str().unwrap()], b"");
    check_sane("big sidecar", &o);
    let err = text(&o.stderr);
    assert!(
        !o.status.success() && err.contains("pq.toml") && err.contains("1 MiB"),
        "{err}"
    );
    let o = run(&["info", PQ, "--sidecar", side.to_str().unwrap()], b"");
    check_sane("big --sidecar", &o);
    assert!(!o.status.success() && text(&o.stderr).contains("pq.toml"));
}

/// Hostile input of every kind, each with the message it must produce.
#[test]
fn hostile_input_gives_clear_errors() {
    use Expect::{Fail, Ok};
    const DEEP: &[u8] = &[b'['; 100_000];
    const FIXED: &[u8] = br#"<robot name="f">
<link name="base"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
<link name="arm"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
<joint name="j" type="fixed"><parent link="base"/><child link="arm"/></joint>
</robot>"#;
    run_cases(
        "hostile",
        &[
            // state files
            case(
                &["eval", PQ, "--input", "{state}"],
                b"",
                Fail(&["not a valid state", "EOF"]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                b"\x00\xff\xfe\x89PNG\r\n\x1a\n",
                Fail(&["not UTF-8"]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                br#"{"q": {"front_hip": NaN}}"#,
                Fail(&["not a valid state"]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                br#"{"q": {"front_hip": Infinity}}"#,
                Fail(&["not a valid state"]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                br#"{"q": {"front_hip": 1e400}}"#,
                Fail(&["not a valid state", "out of range"]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                br#"{"q": {"front_hip": "0.1"}}"#,
                Fail(&["not a valid state"]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                br#"{"q": {"front_hip": null}}"#,
                Fail(&["not a valid state"]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                br#"{"q": [0.1, 0.2]}"#,
                Fail(&["not a valid state"]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                br#""q""#,
                Fail(&["not a valid state"]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                br#"{"qq": {}}"#,
                Fail(&["unknown field", "qq"]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                br#"{} {}"#,
                Fail(&["not a valid state", "trailing"]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                DEEP,
                Fail(&["not a valid state"]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                br#"{"lambda": [1, 2, 3, 4, 5]}"#,
                Fail(&["\"lambda\" has 5 entries", "4 rows"]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                br#"{"contacts": [{"link": "front_shank", "axes": "xxz"}]}"#,
                Fail(&["front_shank"]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                br#"{"contacts": [{"link": "front_shank", "point": [0, 0]}]}"#,
                Fail(&["not a valid state"]),
            ),
            case(
                &["eval", PQ, "--input", "{state}"],
                br#"{"contacts": []}"#,
                Ok,
            ),
            case(&["eval", PQ, "--input", "{state}"], br#"{}"#, Ok),
            case(
                &["eval", PQ, "--input", "/nonexistent/s.json"],
                b"",
                Fail(&["/nonexistent/s.json"]),
            ),
            case(
                &["eval", PQ, "--input", "models"],
                b"",
                Fail(&["models", "is a directory"]),
            ),
            case(
                &["eval", PQ, "--input", "/dev/zero"],
                b"",
                Fail(&["/dev/zero", "MiB"]),
            ),
            case(&["eval", PQ, "--input", ""], b"", Fail(&["--input"])),
            Case {
                args: &["eval", PQ, "--input", "-"],
                state: b"",
                stdin: b"\xff\xfe",
                expect: Fail(&["standard input", "not UTF-8"]),
            },
            Case {
                args: &["eval", "--robot", "pendubot_4", "--input", "-"],
                state: b"",
                stdin: br#"{"q": {"joint_2": 0.5, "joint_3": -0.4}}"#,
                expect: Ok,
            },
            case(
                &["eval", "--robot", "", "--input", "{state}"],
                b"{}",
                Fail(&["no generated robot named ''"]),
            ),
            case(
                &["eval", "--robot", "pendubot_4", PQ, "--input", "{state}"],
                b"{}",
                Fail(&["cannot be used with"]),
            ),
            // model files
            case(
                &["info", "/nonexistent.urdf"],
                b"",
                Fail(&["/nonexistent.urdf"]),
            ),
            case(
                &["info", "models"],
                b"",
                Fail(&["models", "is a directory"]),
            ),
            case(
                &["info", "/dev/zero"],
                b"",
                Fail(&["/dev/zero", "not a regular file"]),
            ),
            case(
                &["gen", "/dev/zero"],
                b"",
                Fail(&["/dev/zero", "not a regular file"]),
            ),
            case(&["info", "{state}"], b"", Fail(&["malformed XML"])),
            case(&["info", "{state}"], b"\x00\xff\x89PNG", Fail(&["state"])),
            case(
                &["info", PQ, "--sidecar", "models"],
                b"",
                Fail(&["models", "is a directory"]),
            ),
            case(
                &["info", PQ, "--sidecar", "{state}"],
                b"\xff\xfe\x00",
                Fail(&["state"]),
            ),
            case(
                &["info", PQ, "--sidecar", "{state}"],
                b"root = \"spherical\"",
                Fail(&["spherical"]),
            ),
            case(
                &["info", PQ, "--root", "spherical"],
                b"",
                Fail(&["spherical", "fixed, planar, floating"]),
            ),
            case(
                &["info", PQ, "--mimic", "copy"],
                b"",
                Fail(&["copy", "reject, independent"]),
            ),
            case(&["info", PQ, "--root", "floating"], b"", Ok),
            case(
                &["eval", PQ, "--root", "Planar", "--input", "{state}"],
                b"{}",
                Fail(&["Planar"]),
            ),
            case(
                &["gen", "models/pendubot_4.urdf", "--out", "models"],
                b"",
                Fail(&["models"]),
            ),
            case(
                &[
                    "gen",
                    "models/pendubot_4.urdf",
                    "--out",
                    "/nonexistent/x.rs",
                ],
                b"",
                Fail(&["/nonexistent/x.rs"]),
            ),
            // a robot without coordinates (every joint fixed, fixed root)
            Case {
                args: &["eval", "{state}", "--input", "-"],
                state: FIXED,
                stdin: b"{}",
                expect: Fail(&["no coordinates"]),
            },
            case(&["gen", "{state}"], FIXED, Fail(&["no coordinates"])),
            case(
                &["info", "{state}"],
                FIXED,
                Fail(&["no coordinates", "make a joint revolute"]),
            ),
            Case {
                args: &["eval", "{state}", "--root", "planar", "--input", "-"],
                state: FIXED,
                stdin: b"{}",
                expect: Ok,
            },
            // gen --out onto its own input
            case(
                &["gen", "{state}", "--root", "planar", "--out", "{state}"],
                FIXED,
                Fail(&["input of this command"]),
            ),
            // pendubot
            case(&["pendubot", "0"], b"", Fail(&["2..=1000"])),
            case(&["pendubot", "1"], b"", Fail(&["2..=1000"])),
            case(&["pendubot", "1001"], b"", Fail(&["2..=1000"])),
            case(&["pendubot", "-5"], b"", Fail(&["-5"])),
            case(
                &["pendubot", "99999999999999999999"],
                b"",
                Fail(&["99999999999999999999"]),
            ),
            case(&["pendubot", "three"], b"", Fail(&["three"])),
            case(
                &["pendubot", "3", "--out-dir", "{state}"],
                b"",
                Fail(&["state"]),
            ),
            case(
                &["pendubot", "3", "--out-dir", "/proc/nope"],
                b"",
                Fail(&["/proc/nope"]),
            ),
        ],
    );
}

/// A closed standard output (`| head -c0`) ends every command quietly
/// (exit 0, nothing on standard error), and files are written whatever
/// happens to standard output.
#[test]
fn closed_stdout_ends_quietly_and_keeps_files() {
    let dir = Scratch::new("pipe");
    let state = dir.file("s.json", br#"{"q": {"front_knee": 0.3}}"#);
    let out_rs = dir.0.join("gen.rs");
    let pend = dir.0.join("pend");
    let cases: Vec<(Vec<&str>, Vec<PathBuf>)> = vec![
        (vec!["info", MC], vec![]),
        (vec!["eval", PQ, "--input", state.to_str().unwrap()], vec![]),
        (
            vec![
                "eval",
                "--robot",
                "planar_quadruped",
                "--input",
                state.to_str().unwrap(),
            ],
            vec![],
        ),
        (vec!["gen", "models/pendubot_4.urdf"], vec![]),
        (
            vec![
                "gen",
                "models/pendubot_4.urdf",
                "--out",
                out_rs.to_str().unwrap(),
            ],
            vec![out_rs.clone()],
        ),
        (
            vec![
                "bench",
                "--robot",
                "pendubot_4",
                "--function",
                "rnea",
                "--samples",
                "1",
                "--sample-ms",
                "1",
            ],
            vec![],
        ),
        (
            vec!["pendubot", "5", "--out-dir", pend.to_str().unwrap()],
            vec![pend.join("pendubot_5.urdf"), pend.join("pendubot_5.toml")],
        ),
        (vec!["info", "--help"], vec![]),
    ];
    for (args, files) in cases {
        // the reader (`true`) has exited before rbdgen starts writing
        let o = Command::new("sh")
            .arg("-c")
            .arg(r#"{ sleep 0.3; "$0" "$@"; echo "exit=$?" >&2; } | true"#)
            .arg(env!("CARGO_BIN_EXE_rbdgen"))
            .args(&args)
            .current_dir(common::root())
            .output()
            .unwrap();
        let err = text(&o.stderr);
        assert!(
            err.trim() == "exit=0"
                || (args[0] == "gen" && err.ends_with("exit=0\n") && !err.contains("error")),
            "rbdgen {}: with stdout closed:\n{err}",
            args.join(" ")
        );
        for f in &files {
            assert!(
                f.is_file(),
                "rbdgen {}: {} not written",
                args.join(" "),
                f.display()
            );
        }
        assert!(!err.contains("panicked"));
    }
    assert!(
        rbdgen_codegen::load(pend.join("pendubot_5.urdf")).is_ok(),
        "the pendubot written with a closed stdout loads"
    );
}

/// `info` prints every number finite and readable: a tiny mass is not
/// shown as 0, a huge one is not 300 digits long.
#[test]
fn info_prints_extreme_masses_readably() {
    let dir = Scratch::new("info");
    let urdf = |mass: &str| {
        format!(
            r#"<robot name="r">
<link name="base"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
<link name="arm"><inertial><origin xyz="1 0 0"/><mass value="{mass}"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
<joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#
        )
    };
    for (k, (m, shown)) in [
        ("1e-320", "e-320 kg"),
        ("1e308", "e308 kg"),
        ("2", " 2.000000 kg"),
    ]
    .iter()
    .enumerate()
    {
        let f = dir.file(&format!("r{k}.urdf"), urdf(m).as_bytes());
        let o = run(&["info", f.to_str().unwrap()], b"");
        let what = format!("info, mass {m}");
        check_sane(&what, &o);
        if o.status.success() {
            let s = text(&o.stdout);
            assert!(s.contains(shown), "{what}: lacks {shown:?}:\n{s}");
            assert!(s.lines().all(|l| l.len() < 200), "{what}:\n{s}");
        } else {
            // the loader may refuse a mass whose dynamics overflow
            assert!(
                text(&o.stderr).contains("mass"),
                "{what}: {}",
                text(&o.stderr)
            );
        }
    }
}

/// A sidecar's contacts are bounded too: `gen` refuses to compile more
/// than 256, `eval` to evaluate them all at once (the state can select a
/// few).
#[test]
fn sidecar_contacts_are_bounded() {
    let dir = Scratch::new("sidecar");
    let urdf = dir.file("pq.urdf", &std::fs::read(common::repo(PQ)).unwrap());
    let mut side = String::from("root = \"planar\"\n");
    for i in 0..300 {
        side.push_str(&format!(
            "[[contacts]]\nname = \"c{i}\"\nlink = \"front_shank\"\npoint = [0.0, 0.0, -0.195]\n"
        ));
    }
    dir.file("pq.toml", side.as_bytes());
    let o = run(&["gen", urdf.to_str().unwrap()], b"");
    check_sane("gen", &o);
    let err = text(&o.stderr);
    assert!(
        !o.status.success() && err.contains("300 contacts") && err.contains("at most 256"),
        "{err}"
    );
    let all = dir.file("all.json", b"{}");
    let o = run(
        &[
            "eval",
            urdf.to_str().unwrap(),
            "--input",
            all.to_str().unwrap(),
        ],
        b"",
    );
    check_sane("eval", &o);
    let err = text(&o.stderr);
    assert!(
        !o.status.success() && err.contains("the sidecar lists 300 contacts"),
        "{err}"
    );
    let one = dir.file("one.json", br#"{"contacts": [{"link": "front_shank"}]}"#);
    let o = run(
        &[
            "eval",
            urdf.to_str().unwrap(),
            "--input",
            one.to_str().unwrap(),
        ],
        b"",
    );
    check_sane("eval one", &o);
    assert!(o.status.success(), "{}", text(&o.stderr));
}

/// Issue 14: `eval` on a model loaded with `massless = "allow"` prints what
/// exists (inverse dynamics, their derivatives, the mass matrix) and names
/// the fields that invert the singular mass matrix, and why.
#[test]
fn eval_of_a_massless_model_prints_what_exists_and_names_the_rest() {
    let dir = Scratch::new("eval-massless");
    let urdf = dir.file(
        "arm.urdf",
        br#"<robot name="arm">
  <link name="base"/>
  <joint name="j0" type="revolute">
    <parent link="base"/><child link="upper"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
  <link name="upper">
    <inertial><origin xyz="0.3 0 0"/><mass value="1.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="hand_joint" type="revolute">
    <parent link="upper"/><child link="hand"/><origin xyz="0.6 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
  <link name="hand"/>
</robot>"#,
    );
    let state = br#"{"q": {"j0": 0.3, "hand_joint": -0.5}, "v": {"j0": 0.7}, "tau": {"j0": 1.0}}"#;
    let path = urdf.to_str().unwrap();
    for (sidecar, contacts) in [
        ("massless = \"allow\"\n", false),
        (
            "massless = \"allow\"\n[[contacts]]\nname = \"tip\"\nlink = \"upper\"\npoint = [0.6, 0.0, 0.0]\naxes = \"z\"\n",
            true,
        ),
    ] {
        let toml = dir.file("arm.toml", sidecar.as_bytes());
        let o = run(
            &[
                "eval",
                path,
                "--sidecar",
                toml.to_str().unwrap(),
                "--input",
                "-",
            ],
            state,
        );
        let (out, err) = (text(&o.stdout), text(&o.stderr));
        assert!(o.status.success(), "{sidecar}: {err}");
        check_sane("eval massless", &o);
        let v: Value = serde_json::from_str(&out).unwrap();
        for present in ["rnea", "mass_matrix", "rnea_dq", "rnea_dv", "mrneac_hess"] {
            assert!(v.get(present).is_some(), "{present} missing: {out}");
        }
        let mut absent = vec![
            "forward",
            "forward_dq",
            "forward_dv",
            "forward_dtau",
            "forward_hess",
        ];
        if contacts {
            absent.push("impact");
            assert!(v.get("contact_jacobian").is_some(), "{out}");
        }
        let unavailable = v["unavailable"].as_object().expect("an unavailable object");
        assert_eq!(unavailable.len(), absent.len(), "{out}");
        for field in absent {
            assert!(v.get(field).is_none(), "{field} present: {out}");
            let why = unavailable[field].as_str().unwrap();
            assert!(
                why.contains("'hand_joint'") && why.contains("singular"),
                "{why}"
            );
            assert!(
                err.contains(&format!("note: \"{field}\" is unavailable: ")),
                "{err}"
            );
        }
    }
}
