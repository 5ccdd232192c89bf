//! `player.html` (the binary's `player`): the page is self-contained and its data
//! checked, and in headless Chromium (Debian's `chromium`) it loads without a
//! script error, follows `?t=` / `?paused=1`, and its screenshots at two times
//! show the robot (robot-coloured pixels over a robot-sized area) in two
//! different poses — for the planar quadruped's bound and the Mini
//! Cheetah's, both from their warm starts.
//!
//! Without Chromium the browser tests print why and pass, unless
//! `RBDGEN_REQUIRE_CHROMIUM=1` (CI), where they fail.

// the player is the binary's module: compiled here from its source
use rbdgen::robots;
#[path = "../src"]
#[allow(dead_code)]
mod src {
    pub mod player;
}
use rbdgen::robots::mini_cheetah::Generated as Cheetah;
use rbdgen::robots::planar_quadruped::Generated as Planar;
use rbdgen_ddp::SecondOrder;
use rbdgen_gaits::problems::mini_cheetah::{self, CheetahSpec};
use rbdgen_gaits::problems::planar_bound::{self, BoundingSpec, options};
use src::player::{
    ContactForce, PlayerError, PlayerInput, PlayerNode, player_html, shipped_player,
};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn planar_page() -> String {
    let opts = options(SecondOrder::Mrneac, 1);
    let s = planar_bound::solver(Planar::new(), &BoundingSpec::default(), opts).unwrap();
    shipped_player(
        &s,
        "planar_quadruped",
        "planar quadruped bound (warm start)",
    )
    .unwrap()
}

fn cheetah_page() -> String {
    let opts = options(SecondOrder::Mrneac, 1);
    let s = mini_cheetah::solver(Cheetah::new(), &CheetahSpec::default(), opts).unwrap();
    shipped_player(&s, "mini_cheetah", "Mini Cheetah 3D bound (warm start)").unwrap()
}

/// The text between the data element's tags.
fn data_text(page: &str) -> &str {
    let start = page
        .find(r#"<script id="data" type="application/json">"#)
        .unwrap();
    let rest = &page[start..];
    let open = rest.find('>').unwrap() + 1;
    let close = rest.find("</script>").unwrap();
    &rest[open..close]
}

/// The page's data.
fn data(page: &str) -> serde_json::Value {
    serde_json::from_str(data_text(page)).unwrap()
}

#[test]
fn the_page_is_self_contained_and_its_data_consistent() {
    for page in [planar_page(), cheetah_page()] {
        for banned in ["http://", "https://", " src=", "<link", "@import", "fetch("] {
            assert!(!page.contains(banned), "the page references {banned}");
        }
        assert!(page.len() < 1 << 20, "{} bytes", page.len());
        let d = data(&page);
        let n = d["times"].as_array().unwrap().len();
        let nb = d["bodies"].as_array().unwrap().len();
        assert!(n > 10 && nb >= 5, "{n} frames, {nb} bodies");
        for key in ["poses", "forces", "phase", "impact"] {
            assert_eq!(d[key].as_array().unwrap().len(), n, "{key}");
        }
        for p in d["poses"].as_array().unwrap() {
            assert_eq!(p.as_array().unwrap().len(), 12 * nb);
        }
        // some frame has stance forces that carry about the weight
        let w = d["weight"].as_f64().unwrap();
        let most = d["forces"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| {
                f.as_array()
                    .unwrap()
                    .iter()
                    .map(|c| c[6].as_f64().unwrap())
                    .sum::<f64>()
            })
            .fold(0.0, f64::max);
        assert!(
            most > 0.3 * w,
            "largest total normal force {most} N, weight {w} N"
        );
    }
}

#[test]
fn the_feet_are_where_the_generated_robot_puts_them() {
    use rbdgen_runtime::Robot;
    let opts = options(SecondOrder::Mrneac, 1);
    let s = mini_cheetah::solver(Cheetah::new(), &CheetahSpec::default(), opts).unwrap();
    let d = data(&shipped_player(&s, "mini_cheetah", "t").unwrap());
    let mut robot = Cheetah::new();
    let names: Vec<String> = robot.contacts().iter().map(|c| c.name.clone()).collect();
    let mut p = vec![0.0; robot.contact_rows()];
    let mut checked = 0;
    for (k, forces) in d["forces"].as_array().unwrap().iter().enumerate() {
        robot.contact_positions(&s.states()[k].as_slice()[..18], &mut p);
        for f in forces.as_array().unwrap() {
            let name = &d["contacts"][f[0].as_f64().unwrap() as usize];
            let c = names.iter().position(|n| n == name).unwrap();
            for i in 0..3 {
                let e = (f[1 + i].as_f64().unwrap() - p[3 * c + i]).abs();
                assert!(e < 2e-5, "frame {k}, {name}, axis {i}: {e}");
            }
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked} contact points");
}

#[test]
fn rbdgen_ddp_writes_the_player_beside_the_trajectory() {
    let dir = std::env::temp_dir().join(format!("rbdgen-player-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_rbdgen"))
        .args(["ddp", "--max-iterations", "1", "--quiet", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("player.html"));
    let page = std::fs::read_to_string(dir.join("player.html")).unwrap();
    let traj: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("trajectory.json")).unwrap())
            .unwrap();
    let d = data(&page);
    let (a, b) = (
        d["times"].as_array().unwrap(),
        traj["time"].as_array().unwrap(),
    );
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert!((x.as_f64().unwrap() - y.as_f64().unwrap()).abs() < 1e-5);
    }
    // the trunk's height follows the states' root_z
    let root_z = traj["q"]["root_z"].as_array().unwrap();
    let nb = d["bodies"].as_array().unwrap().len();
    assert_eq!(d["bodies"][0]["name"], "body");
    let poses = d["poses"].as_array().unwrap();
    assert_eq!(poses.len(), root_z.len());
    for (pose, x) in poses.iter().zip(root_z) {
        assert_eq!(pose.as_array().unwrap().len(), 12 * nb);
        let z = pose[11].as_f64().unwrap();
        assert!((z - x.as_f64().unwrap()).abs() < 1e-4, "{z} vs {x}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn one_node(q: Vec<f64>, time: f64) -> PlayerNode {
    PlayerNode {
        time,
        q,
        phase: "stance".into(),
        impact: false,
        contacts: vec![ContactForce {
            name: "front_foot".into(),
            position: [0.0; 3],
            force: [0.0, 0.0, 40.0],
        }],
    }
}

#[test]
fn bad_input_is_a_named_error_and_names_cannot_end_the_script() {
    let shipped = rbdgen::robots::find("planar_quadruped").unwrap();
    let model = rbdgen::robots::model(shipped);
    let input = |nodes: &[PlayerNode], title| {
        player_html(&PlayerInput {
            title,
            model: &model,
            urdf: Some(shipped.urdf),
            ground: 0.0,
            nodes,
        })
    };
    let ok = one_node(vec![0.0; 7], 0.0);
    assert!(matches!(input(&[], "x"), Err(PlayerError::NoNodes)));
    let mut nan = ok.clone();
    nan.q[3] = f64::NAN;
    let e = input(&[nan], "x").unwrap_err();
    assert!(e.to_string().contains("front_hip"), "{e}");
    let mut inf = ok.clone();
    inf.contacts[0].force[2] = f64::INFINITY;
    assert!(matches!(
        input(&[inf], "x"),
        Err(PlayerError::NotFinite { .. })
    ));
    let short = one_node(vec![0.0; 6], 0.0);
    assert!(matches!(
        input(&[short], "x"),
        Err(PlayerError::WrongLength { len: 6, .. })
    ));
    let back = [one_node(vec![0.0; 7], 1.0), one_node(vec![0.0; 7], 0.5)];
    assert!(matches!(
        input(&back, "x"),
        Err(PlayerError::Decreasing { node: 1, .. })
    ));
    let mut far = ok.clone();
    far.q[0] = 1e300;
    far.contacts[0].position[0] = 1e300;
    let far = input(&[far], "far").unwrap();
    let text = data_text(&far);
    assert!(!text.contains("null") && text.contains("e+300"), "{text}");
    let page = input(&[ok], "</script><script>alert(1)</script> /*SCRIPT*/").unwrap();
    assert_eq!(
        page.matches("</script>").count(),
        2,
        "only the page's own script ends"
    );
    assert_eq!(
        data(&page)["title"],
        "</script><script>alert(1)</script> /*SCRIPT*/"
    );
}

// ---------- headless Chromium ----------

fn chromium() -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    for name in ["chromium", "chromium-browser", "google-chrome"] {
        for dir in std::env::split_paths(&path) {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    if std::env::var("RBDGEN_REQUIRE_CHROMIUM").as_deref() == Ok("1") {
        panic!("RBDGEN_REQUIRE_CHROMIUM=1 but no chromium on PATH: apt-get install -y chromium");
    }
    eprintln!(
        "skipped: no chromium on PATH (apt-get install -y chromium; RBDGEN_REQUIRE_CHROMIUM=1 makes this fail)"
    );
    None
}

fn out_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("player");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs headless Chromium with `args` (its own profile), killed after 120 s;
/// its standard output (through a file: a pipe would fill while it runs).
fn run_chromium(exe: &Path, args: &[String], profile: &Path) -> String {
    std::fs::create_dir_all(profile).unwrap();
    let stdout = profile.join("stdout.txt");
    let mut child = Command::new(exe)
        .args([
            "--headless=new",
            "--disable-gpu",
            "--no-sandbox",
            "--no-first-run",
            "--hide-scrollbars",
            "--disable-dev-shm-usage",
            "--force-device-scale-factor=1",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .stdout(std::fs::File::create(&stdout).unwrap())
        .stderr(Stdio::null())
        .spawn()
        .expect("chromium starts");
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("chromium did not finish in 120 s: {args:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let status = child.wait().unwrap();
    assert!(status.success(), "chromium {args:?}: {status:?}");
    String::from_utf8_lossy(&std::fs::read(&stdout).unwrap()).into_owned()
}

/// RGB pixels of a PNG, with its size.
fn pixels(png_file: &Path) -> (usize, usize, Vec<[u8; 3]>) {
    let decoder = png::Decoder::new(std::fs::File::open(png_file).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let ch = info.color_type.samples();
    assert!(
        ch >= 3 && info.bit_depth == png::BitDepth::Eight,
        "{info:?}"
    );
    let px = buf[..info.buffer_size()]
        .chunks(ch)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width as usize, info.height as usize, px)
}

/// The robot's colours: the legs' orange and red, the trunk's blue
/// (shaded); the sky, ground, grid, text and green arrows are none of them.
fn robot_coloured([r, g, b]: [u8; 3]) -> bool {
    let (r, g, b) = (r as i32, g as i32, b as i32);
    let warm = r > 120 && r - b > 70 && r - g > 25;
    let blue = b > 90 && b - r > 45 && b - g > 15;
    warm || blue
}

/// Robot-coloured pixels above the timeline and the control bar, and the
/// height of the box around them.
fn robot_pixels(w: usize, h: usize, px: &[[u8; 3]]) -> (usize, usize) {
    let (mut count, mut top, mut bottom) = (0, h, 0);
    for y in 0..h.saturating_sub(150) {
        for x in 0..w {
            if robot_coloured(px[y * w + x]) {
                count += 1;
                top = top.min(y);
                bottom = bottom.max(y);
            }
        }
    }
    (count, bottom.saturating_sub(top))
}

fn browser_check(name: &str, page: &str, times: [f64; 2]) {
    let Some(exe) = chromium() else { return };
    let dir = out_dir();
    let file = dir.join(format!("{name}.html"));
    std::fs::write(&file, page).unwrap();
    let url = |t: f64| format!("file://{}?t={t}&paused=1", file.display());
    let mut shots = Vec::new();
    for (i, &t) in times.iter().enumerate() {
        let profile = dir.join(format!("profile-{name}-{i}"));
        let dom = run_chromium(&exe, &["--dump-dom".into(), url(t)], &profile);
        let status = dom
            .lines()
            .find(|l| l.contains(r#"id="status""#))
            .unwrap_or_else(|| panic!("{name}: no status element in\n{dom}"));
        assert!(
            status.contains(r#"data-status="ok""#),
            "{name} at t = {t}: {status}"
        );
        assert!(
            status.contains(&format!(r#"data-t="{t:.4}""#)),
            "{name}: {status}"
        );
        let png_file = dir.join(format!("{name}-t{t}.png"));
        let _ = std::fs::remove_file(&png_file);
        run_chromium(
            &exe,
            &[
                format!("--screenshot={}", png_file.display()),
                "--window-size=1000,700".into(),
                url(t),
            ],
            &profile,
        );
        let (w, h, px) = pixels(&png_file);
        assert_eq!((w, h), (1000, 700));
        let (count, tall) = robot_pixels(w, h, &px);
        assert!(
            count > 3000 && tall > 80,
            "{name} at t = {t}: {count} robot pixels over {tall} rows ({})",
            png_file.display()
        );
        shots.push(px);
        let _ = std::fs::remove_dir_all(&profile);
    }
    let differ = shots[0]
        .iter()
        .zip(&shots[1])
        .filter(|(a, b)| (0..3).any(|c| (a[c] as i32 - b[c] as i32).abs() > 30))
        .count();
    assert!(
        differ > 1000,
        "{name}: the frames at t = {times:?} differ in {differ} pixels"
    );
}

#[test]
fn the_planar_player_runs_in_headless_chromium() {
    browser_check("planar", &planar_page(), [0.1, 0.3]);
}

#[test]
fn the_cheetah_player_runs_in_headless_chromium() {
    browser_check("cheetah", &cheetah_page(), [0.1, 0.25]);
}
