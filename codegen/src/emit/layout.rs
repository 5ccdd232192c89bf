//! What every entry of a generated function's arrays is, as comment text:
//! the input `x[i]` as `vector.coordinate` (`q.root_x`, `lambda.LF_FOOT.z`,
//! `wp.tip.y`), the output blocks of `y` with their shapes, and which chunk
//! writes each scratch slot `w[s]`. Model names pass through [`doc_text`],
//! so they can never end the comment they are in.

use super::names::doc_text;
use crate::compile::functions::Function;
use crate::model::Model;
use std::fmt::Write;

/// Comment lines wrap after about this many characters.
const WIDTH: usize = 100;

/// The layout of one function's input and output arrays.
pub(super) struct Layout {
    /// `(vector, first index, length)` of the inputs, in order.
    inputs: Vec<(&'static str, usize, usize)>,
    /// One label per input entry: `vector.coordinate` or `vector.row`.
    labels: Vec<String>,
    /// `(block, first index, rows, cols)` of the outputs, in order.
    outputs: Vec<(&'static str, usize, usize, usize)>,
}

impl Layout {
    /// The layout of `f` on `model` (contact rows from its sidecar contacts,
    /// task rows from its task frames).
    pub(super) fn new(model: &Model, f: Function) -> Layout {
        let coords: Vec<String> = model
            .coordinate_bodies()
            .iter()
            .map(|b| doc_text(&b.joint_name))
            .collect();
        let per_axis = |name: &str, axes: &str| {
            let name = doc_text(name);
            axes.chars()
                .map(move |a| format!("{name}.{a}"))
                .collect::<Vec<_>>()
        };
        let contact_rows: Vec<String> = model
            .contacts
            .iter()
            .flat_map(|c| per_axis(&c.name, c.axes.as_str()))
            .collect();
        let frame_rows: Vec<String> = model
            .task_frames(&model.contacts)
            .iter()
            .flat_map(|fr| per_axis(&fr.name, "xyz"))
            .collect();
        let task = matches!(f, Function::TaskKinematics | Function::TaskHess);
        let rows = if task { &frame_rows } else { &contact_rows };
        let (n, r) = (coords.len(), rows.len());
        let mut layout = Layout {
            inputs: Vec::new(),
            labels: Vec::new(),
            outputs: Vec::new(),
        };
        for (name, len) in f.inputs(n, r) {
            let entries: Vec<String> = match name {
                "lambda" | "pi" | "impulse" | "wp" | "wv" => rows.clone(),
                "wc" => ["x", "y", "z"].map(String::from).to_vec(),
                _ => coords.clone(),
            };
            debug_assert_eq!(entries.len(), len, "{name} of {}", f.name());
            layout.inputs.push((name, layout.labels.len(), len));
            layout
                .labels
                .extend(entries.iter().map(|e| format!("{name}.{e}")));
        }
        let mut start = 0;
        for (name, rows, cols) in f.outputs(n, r) {
            layout.outputs.push((name, start, rows, cols));
            start += rows * cols;
        }
        layout
    }

    /// The module's header comment: the input vectors and output blocks by
    /// index range, and what the scratch array holds.
    pub(super) fn header(&self, name: &str) -> String {
        let inputs: Vec<String> = self
            .inputs
            .iter()
            .map(|(v, s, l)| format!("{v} = x[{s}..{}]", s + l))
            .collect();
        let outputs: Vec<String> = self
            .outputs
            .iter()
            .map(|(b, s, r, c)| format!("{b} = y[{s}..{}] ({r}x{c})", s + r * c))
            .collect();
        let mut text = String::new();
        wrap(&mut text, &format!("{name}: inputs"), &inputs);
        wrap(&mut text, "outputs", &outputs);
        text.push_str(
            "// a matrix block is column-major: entry (i, j) of a block at y[s..] is y[s + i + rows*j].\n\
             // w: scratch shared by all functions, values one chunk computes and later ones read;\n\
             //   each chunk lists the w[..] it writes and reads.\n",
        );
        text
    }

    /// The comment at the top of a chunk: the inputs it reads, each by
    /// index and label (`x[5] v.joint2`), and its scratch traffic.
    pub(super) fn chunk_comment(&self, inputs: &[usize], writes: &[u32], reads: &[u32]) -> String {
        let mut text = String::new();
        let entries: Vec<String> = inputs
            .iter()
            .map(|&i| match self.labels.get(i) {
                Some(l) => format!("x[{i}] {l}"),
                None => format!("x[{i}]"),
            })
            .collect();
        if !entries.is_empty() {
            wrap(&mut text, "reads", &entries);
        }
        if !writes.is_empty() {
            wrap(&mut text, "scratch: writes", &ranges(writes));
        }
        if !reads.is_empty() {
            wrap(&mut text, "scratch: reads", &ranges(reads));
        }
        text
    }
}

/// `// head a, b, c` wrapped at [`WIDTH`] characters (continuations
/// indented).
fn wrap(text: &mut String, head: &str, items: &[String]) {
    let mut line = format!("// {head} ");
    let mut fresh = true;
    for (k, item) in items.iter().enumerate() {
        let sep = if k + 1 < items.len() { "," } else { "" };
        if line.len() + item.len() + sep.len() > WIDTH && !fresh {
            text.push_str(line.trim_end());
            text.push('\n');
            line = "//   ".to_string();
        }
        let _ = write!(line, "{item}{sep} ");
        fresh = false;
    }
    text.push_str(line.trim_end());
    text.push('\n');
}

/// Sorted slots as `w[a..b]` ranges and single `w[s]`s.
fn ranges(slots: &[u32]) -> Vec<String> {
    let mut sorted = slots.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    let mut out: Vec<String> = Vec::new();
    let mut k = 0;
    while k < sorted.len() {
        let start = sorted[k];
        let mut end = start;
        while k + 1 < sorted.len() && sorted[k + 1] == end + 1 {
            k += 1;
            end += 1;
        }
        out.push(if end == start {
            format!("w[{start}]")
        } else {
            format!("w[{start}..{}]", end + 1)
        });
        k += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_merge_consecutive_slots() {
        assert_eq!(
            ranges(&[7, 0, 1, 2, 5, 9, 8]),
            ["w[0..3]", "w[5]", "w[7..10]"]
        );
        assert_eq!(ranges(&[3, 3]), ["w[3]"]);
    }

    #[test]
    fn wrapped_lines_stay_short_and_keep_every_item() {
        let items: Vec<String> = (0..40).map(|i| format!("x[{i}] q.joint{i}")).collect();
        let mut text = String::new();
        wrap(&mut text, "reads", &items);
        assert!(
            text.lines()
                .all(|l| l.len() <= WIDTH && l.starts_with("// "))
        );
        for item in &items {
            assert!(text.contains(item.as_str()), "{item} missing from {text}");
        }
    }
}
