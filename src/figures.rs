//! Small dependency-free SVG figures: line plots, strip plots, stick-figure
//! snapshots and an SMIL animation (plays in any browser).

const W: f64 = 720.0;
const H: f64 = 420.0;
const M: f64 = 60.0;
const COLORS: [&str; 4] = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"];

fn header(w: f64, h: f64) -> String {
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    )
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn axes(title: &str, xlabel: &str, ylabel: &str) -> String {
    format!(
        "<text x=\"{}\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">{}</text>\n<line x1=\"{M}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/>\n<line x1=\"{M}\" y1=\"{M}\" x2=\"{M}\" y2=\"{}\" stroke=\"black\"/>\n<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n<text x=\"16\" y=\"{}\" text-anchor=\"middle\" transform=\"rotate(-90 16 {})\">{}</text>\n",
        W / 2.0,
        esc(title),
        H - M,
        W - M,
        H - M,
        H - M,
        W / 2.0,
        H - 18.0,
        esc(xlabel),
        H / 2.0,
        H / 2.0,
        esc(ylabel)
    )
}

fn ticks_y(lo: f64, hi: f64, log: bool) -> String {
    let mut s = String::new();
    for i in 0..=4 {
        let f = i as f64 / 4.0;
        let v = lo + f * (hi - lo);
        let y = H - M - f * (H - 2.0 * M);
        let label = if log { 10f64.powf(v) } else { v };
        s += &format!(
            "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{:.3e}</text><line x1=\"{}\" y1=\"{y}\" x2=\"{M}\" y2=\"{y}\" stroke=\"black\"/>\n",
            M - 6.0,
            y + 4.0,
            label,
            M - 4.0
        );
    }
    s
}

fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 * lo.abs().max(1.0) {
        return (lo - 0.5, hi + 0.5);
    }
    (lo, hi)
}

/// Lines over their index, optionally with a log-scaled y axis.
pub fn line_plot(
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[(&str, &[f64])],
    log_y: bool,
) -> String {
    let tr = |v: f64| if log_y { v.max(1e-300).log10() } else { v };
    let (lo, hi) = range(series.iter().flat_map(|s| s.1.iter().map(|&v| tr(v))));
    let n = series.iter().map(|s| s.1.len()).max().unwrap_or(1).max(2);
    let mut s = header(W, H);
    s += &axes(title, xlabel, ylabel);
    s += &ticks_y(lo, hi, log_y);
    s += &format!(
        "<text x=\"{M}\" y=\"{}\">1</text><text x=\"{}\" y=\"{}\" text-anchor=\"end\">{n}</text>\n",
        H - M + 16.0,
        W - M,
        H - M + 16.0
    );
    for (k, (name, v)) in series.iter().enumerate() {
        let pts: Vec<String> = v
            .iter()
            .enumerate()
            .filter(|(_, y)| y.is_finite())
            .map(|(i, &y)| {
                let px = M + i as f64 / (n - 1) as f64 * (W - 2.0 * M);
                let py = H - M - (tr(y) - lo) / (hi - lo) * (H - 2.0 * M);
                format!("{px:.1},{py:.1}")
            })
            .collect();
        let c = COLORS[k % COLORS.len()];
        s += &format!(
            "<polyline fill=\"none\" stroke=\"{c}\" stroke-width=\"2\" points=\"{}\"/>\n",
            pts.join(" ")
        );
        s += &format!(
            "<text x=\"{}\" y=\"{}\" fill=\"{c}\">{}</text>\n",
            W - M - 100.0,
            M + 16.0 * k as f64,
            esc(name)
        );
    }
    s + "</svg>\n"
}

/// One column of points per series (e.g. run times per method), with the
/// median marked.
pub fn strip_plot(title: &str, ylabel: &str, series: &[(&str, Vec<f64>)]) -> String {
    let (lo, hi) = range(
        series
            .iter()
            .flat_map(|s| s.1.iter().map(|v| v.max(1e-12).log10())),
    );
    let (lo, hi) = (lo - 0.1, hi + 0.1);
    let mut s = header(W, H);
    s += &axes(title, "method", &format!("{ylabel} (log scale)"));
    s += &ticks_y(lo, hi, true);
    let k = series.len().max(1) as f64;
    for (i, (name, v)) in series.iter().enumerate() {
        let cx = M + (i as f64 + 0.5) / k * (W - 2.0 * M);
        let c = COLORS[i % COLORS.len()];
        for (j, &y) in v.iter().enumerate() {
            let py = H - M - (y.max(1e-12).log10() - lo) / (hi - lo) * (H - 2.0 * M);
            let jitter = ((j * 37) % 21) as f64 - 10.0;
            s += &format!(
                "<circle cx=\"{:.1}\" cy=\"{py:.1}\" r=\"3\" fill=\"{c}\" fill-opacity=\"0.6\"/>\n",
                cx + 2.0 * jitter
            );
        }
        let mut sorted = v.clone();
        sorted.sort_by(|a, b| a.total_cmp(b));
        if !sorted.is_empty() {
            let m = sorted[sorted.len() / 2];
            let py = H - M - (m.max(1e-12).log10() - lo) / (hi - lo) * (H - 2.0 * M);
            s += &format!(
                "<line x1=\"{:.1}\" y1=\"{py:.1}\" x2=\"{:.1}\" y2=\"{py:.1}\" stroke=\"black\" stroke-width=\"2\"/>\n",
                cx - 40.0,
                cx + 40.0
            );
            s += &format!(
                "<text x=\"{cx:.1}\" y=\"{}\" text-anchor=\"middle\">{} (median {:.3})</text>\n",
                H - M + 16.0,
                esc(name),
                m
            );
        }
    }
    s + "</svg>\n"
}

struct View {
    x0: f64,
    z0: f64,
    scale: f64,
    height: f64,
}

impl View {
    fn fit(frames: &[Vec<(f64, f64)>], ground: f64, width: f64) -> View {
        let (xl, xh) = range(frames.iter().flatten().map(|p| p.0));
        let (zl, zh) = range(frames.iter().flatten().map(|p| p.1).chain([ground]));
        let scale = (width - 40.0) / (xh - xl).max(1e-3);
        View {
            x0: xl - 20.0 / scale,
            z0: zh + 20.0 / scale,
            scale,
            height: (zh - zl) * scale + 60.0,
        }
    }
    fn p(&self, (x, z): (f64, f64)) -> String {
        format!(
            "{:.1},{:.1}",
            (x - self.x0) * self.scale,
            (self.z0 - z) * self.scale
        )
    }
}

/// `count` evenly spaced stick figures over the motion, overlaid, with the
/// ground line (like the seed paper's Fig. 1).
pub fn stick_snapshots(frames: &[Vec<(f64, f64)>], count: usize, ground: f64) -> String {
    let v = View::fit(frames, ground, 900.0);
    let mut s = header(900.0, v.height);
    let gz = (v.z0 - ground) * v.scale;
    s += &format!(
        "<line x1=\"0\" y1=\"{gz:.1}\" x2=\"900\" y2=\"{gz:.1}\" stroke=\"#555\" stroke-width=\"2\"/>\n"
    );
    let n = frames.len();
    for i in 0..count.max(1) {
        let k = if count <= 1 {
            0
        } else {
            i * (n - 1) / (count - 1)
        };
        let pts: Vec<String> = frames[k].iter().map(|&p| v.p(p)).collect();
        let shade = 200 - (150 * i / count.max(1)) as i32;
        s += &format!(
            "<polyline fill=\"none\" stroke=\"rgb({shade},{shade},255)\" stroke-width=\"3\" stroke-linejoin=\"round\" points=\"{}\"/>\n",
            pts.join(" ")
        );
    }
    s + "</svg>\n"
}

/// The motion as an SVG animation (SMIL), real time, looping.
pub fn stick_animation(frames: &[Vec<(f64, f64)>], times: &[f64], ground: f64) -> String {
    let v = View::fit(frames, ground, 900.0);
    let mut s = header(900.0, v.height);
    let gz = (v.z0 - ground) * v.scale;
    s += &format!(
        "<line x1=\"0\" y1=\"{gz:.1}\" x2=\"900\" y2=\"{gz:.1}\" stroke=\"#555\" stroke-width=\"2\"/>\n"
    );
    let total = times.last().copied().unwrap_or(1.0).max(1e-3);
    // every 5th frame keeps the file small
    let idx: Vec<usize> = (0..frames.len())
        .step_by(5)
        .chain([frames.len() - 1])
        .collect();
    let values: Vec<String> = idx
        .iter()
        .map(|&k| {
            frames[k]
                .iter()
                .map(|&p| v.p(p))
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect();
    let key: Vec<String> = idx
        .iter()
        .map(|&k| format!("{:.4}", times[k] / total))
        .collect();
    s += &format!(
        "<polyline fill=\"none\" stroke=\"#1f77b4\" stroke-width=\"4\" stroke-linejoin=\"round\" points=\"{}\">\n<animate attributeName=\"points\" dur=\"{:.3}s\" repeatCount=\"indefinite\" keyTimes=\"{}\" values=\"{}\"/>\n</polyline>\n",
        values[0],
        total * 4.0,
        key.join(";"),
        values.join(";")
    );
    s += "<text x=\"10\" y=\"20\">playing at 1/4 speed</text>\n";
    s + "</svg>\n"
}
