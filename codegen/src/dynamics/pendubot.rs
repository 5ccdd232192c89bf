//! Built-in model generators: the n-link pinned pendubot of the seed paper's
//! scaling study.

use std::fmt::Write;

/// URDF of the `n`-link planar pendubot: a serial chain of unit rods (1 m,
/// 1 kg, thin-rod inertia) in the x-z plane on a fixed base, joints
/// `joint_1 .. joint_n` about y. Only `joint_1` is actuated (see
/// [`pendubot_sidecar`]); the tip of the last link is pinned to the ground.
pub fn pendubot_urdf(n: usize) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        s,
        "<!-- {n}-link pinned pendubot, written by `rbdgen pendubot {n}` -->"
    );
    let _ = writeln!(s, "<robot name=\"pendubot_{n}\">");
    let _ = writeln!(s, "  <link name=\"base\"/>");
    for k in 1..=n {
        let parent = if k == 1 {
            "base".to_string()
        } else {
            format!("link_{}", k - 1)
        };
        let z = if k == 1 { 0.0 } else { 1.0 };
        let _ = writeln!(
            s,
            "  <joint name=\"joint_{k}\" type=\"continuous\">\n    <parent link=\"{parent}\"/>\n    <child link=\"link_{k}\"/>\n    <origin xyz=\"0 0 {z}\" rpy=\"0 0 0\"/>\n    <axis xyz=\"0 1 0\"/>\n  </joint>"
        );
        let _ = writeln!(
            s,
            "  <link name=\"link_{k}\">\n    <inertial>\n      <origin xyz=\"0 0 0.5\" rpy=\"0 0 0\"/>\n      <mass value=\"1\"/>\n      <inertia ixx=\"0.08333333333333333\" ixy=\"0\" ixz=\"0\" iyy=\"0.08333333333333333\" iyz=\"0\" izz=\"0.001\"/>\n    </inertial>\n  </link>"
        );
    }
    let _ = writeln!(s, "</robot>");
    s
}

/// Sidecar of the `n`-link pendubot: fixed root, `joint_1` actuated, the tip
/// (`link_n` at z = 1) pinned in x and z.
pub fn pendubot_sidecar(n: usize) -> String {
    format!(
        "# {n}-link pinned pendubot, written by `rbdgen pendubot {n}`\nroot = \"fixed\"\nactuated = [\"joint_1\"]\n\n[[contacts]]\nname = \"tip\"\nlink = \"link_{n}\"\npoint = [0.0, 0.0, 1.0]\naxes = \"xz\"\n"
    )
}
