//! `player.html` as `rbdgen ddp` writes it (the binary's `player`, whose
//! unit tests check the page's data and errors): beside the trajectory,
//! its frames the trajectory's; and in headless Chromium (Debian's
//! `chromium`) it loads without a script error, follows `?t=` /
//! `?paused=1`, and its screenshots at two times show the robot
//! (robot-coloured pixels over a robot-sized area) in two different poses
//! — for the planar quadruped's bound and the Mini Cheetah's, after one
//! iteration from their warm starts.
//!
//! Without Chromium the browser tests print why and pass, unless
//! `RBDGEN_REQUIRE_CHROMIUM=1` (CI), where they fail.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Runs `rbdgen ddp ARGS --max-iterations 1 --quiet --out DIR` into a
/// fresh folder `DIR` under `CARGO_TARGET_TMPDIR`, named `name`; the folder.
fn ddp_run(name: &str, args: &[&str]) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("player-run-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_rbdgen"))
        .arg("ddp")
        .args(args)
        .args(["--max-iterations", "1", "--quiet", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("player.html"));
    dir
}

/// The player page of a one-iteration `rbdgen ddp` run.
fn player_page(name: &str, args: &[&str]) -> String {
    std::fs::read_to_string(ddp_run(name, args).join("player.html")).unwrap()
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
fn rbdgen_ddp_writes_the_player_beside_the_trajectory() {
    let dir = ddp_run("cli", &[]);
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

/// `page()` (run only when Chromium is there) in headless Chromium at
/// `times`.
fn browser_check(name: &str, page: impl FnOnce() -> String, times: [f64; 2]) {
    let Some(exe) = chromium() else { return };
    let page = page();
    let dir = out_dir();
    let file = dir.join(format!("{name}.html"));
    std::fs::write(&file, &page).unwrap();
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
    browser_check("planar", || player_page("planar", &[]), [0.1, 0.3]);
}

#[test]
fn the_cheetah_player_runs_in_headless_chromium() {
    let args = ["--problem", "cheetah", "--mode", "none"];
    browser_check("cheetah", || player_page("cheetah", &args), [0.1, 0.25]);
}
