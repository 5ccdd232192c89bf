//! The emitter is safe on hostile input (issue 10, D7 and D10): names from a
//! URDF or sidecar reach the generated Rust only as escaped string literals,
//! escaped doc strings or sanitized identifiers, and any file stem gives a
//! valid module name.

use proc_macro2::{TokenStream, TokenTree};
use rbdgen_codegen::{emit, load_str, module_name, parse_sidecar};
use std::path::Path;

/// The payload a hostile name tries to smuggle into the module as code.
const PAYLOAD: &str = "pub fn evil() { std::process::exit(42) }";

/// Hostile spellings, each meant to end a comment, a doc comment or a string
/// literal (XML character references, decoded by the parser).
const BREAKERS: [&str; 12] = [
    "&#10;",                  // newline: ends a // comment
    "&#13;",                  // CR: a bare CR is an error in doc comments
    "*/",                     // ends a block comment
    "/*",                     // opens one
    "&quot;",                 // ends a string literal
    "\\",                     // escapes in a literal
    "#",                      // raw-string fences, attributes
    "}",                      // ends an item
    "&#x2028;",               // LINE SEPARATOR
    "&#x202E;",               // RIGHT-TO-LEFT OVERRIDE (a deny-by-default lint)
    "&#x2066;",               // LEFT-TO-RIGHT ISOLATE
    "&#x85;&#x2029;&#xFEFF;", // NEL, PARAGRAPH SEPARATOR, BOM
];

/// A name made of `tag`, every breaker around the payload, and a trailing
/// line comment opener.
fn hostile(tag: &str) -> String {
    let mut s = tag.to_string();
    for b in BREAKERS {
        s.push_str(b);
        s.push_str(PAYLOAD);
    }
    s.push_str("&#10;//");
    s
}

/// The same name as TOML basic-string content.
fn toml_string(xml: &str) -> String {
    xml.replace("&#10;", "\\n")
        .replace("&#13;", "\\r")
        .replace("&quot;", "\\\"")
        .replace("&#x2028;", "\\u2028")
        .replace("&#x202E;", "\\u202E")
        .replace("&#x2066;", "\\u2066")
        .replace("&#x85;&#x2029;&#xFEFF;", "\\u0085\\u2029\\uFEFF")
}

fn hostile_urdf() -> String {
    let (robot, base, arm, tip) = (
        hostile("robot"),
        hostile("base"),
        hostile("arm"),
        hostile("tip"),
    );
    let (shoulder, weld) = (hostile("shoulder"), hostile("weld"));
    format!(
        r#"<robot name="{robot}">
  <link name="{base}"/>
  <joint name="{shoulder}" type="revolute">
    <parent link="{base}"/>
    <child link="{arm}"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="{arm}">
    <inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <joint name="{weld}" type="fixed">
    <parent link="{arm}"/>
    <child link="{tip}"/>
    <origin xyz="1 0 0"/>
  </joint>
  <link name="{tip}"/>
</robot>
"#
    )
}

fn hostile_sidecar() -> String {
    // the backslash breaker is one character in XML but must be escaped in TOML
    let esc = |s: String| toml_string(&s.replace('\\', "\\\\"));
    format!(
        "root = \"planar\"\nactuated = [\"{}\"]\n[[contacts]]\nname = \"contact\"\nlink = \"{}\"\npoint = [0.0, 0.0, -0.1]\n",
        esc(hostile("shoulder")),
        esc(hostile("tip")),
    )
}

/// Every identifier in `ts`, outside literals (doc comments are `#[doc =
/// "..."]` attributes whose text is a literal).
fn idents(ts: TokenStream, out: &mut Vec<String>) {
    for t in ts {
        match t {
            TokenTree::Ident(i) => out.push(i.to_string()),
            TokenTree::Group(g) => idents(g.stream(), out),
            TokenTree::Punct(_) | TokenTree::Literal(_) => {}
        }
    }
}

/// Characters that must never appear raw in generated source: line breaks
/// other than `\n`, bidi controls, and other invisible format characters.
fn forbidden(c: char) -> bool {
    (c.is_control() && c != '\n')
        || matches!(
            c,
            '\u{2028}' | '\u{2029}' | '\u{200E}' | '\u{200F}' | '\u{061C}' | '\u{FEFF}'
        )
        || ('\u{202A}'..='\u{202E}').contains(&c)
        || ('\u{2066}'..='\u{2069}').contains(&c)
}

#[test]
fn d10_hostile_names_never_reach_generated_code_as_code() {
    let file = Path::new("hostile.urdf");
    let sc = parse_sidecar(&hostile_sidecar(), Path::new("hostile.toml"))
        .unwrap_or_else(|e| panic!("{e:?}"));
    let mut model = load_str(&hostile_urdf(), file, &sc, None).unwrap_or_else(|e| panic!("{e}"));
    // the loader refuses such contact names (`[A-Za-z0-9_-]`); a model built
    // in code can still carry one to the emitter
    // (the hostile link name, as the XML parser decoded it)
    model.contacts[0].name = model.contacts[0].link.replacen("tip", "contact", 1);
    assert!(model.name.contains('\n') && model.name.contains("*/"));
    assert!(
        model
            .bodies
            .iter()
            .any(|b| b.joint_name.contains('\u{202E}'))
    );
    assert!(model.contacts[0].name.contains('\r'));
    let g = emit::generate(&model);
    let src = &g.source;
    if let Some((k, c)) = src.char_indices().find(|&(_, c)| forbidden(c)) {
        panic!(
            "raw {c:?} at byte {k}: {:?}",
            &src[k.saturating_sub(80)..k + 8]
        );
    }
    if let Err(e) = syn::parse_file(src) {
        panic!("the module does not parse: {e}");
    }
    let ts: TokenStream = src.parse().expect("tokenizes");
    let mut ids = Vec::new();
    idents(ts, &mut ids);
    for word in ["evil", "exit", "process"] {
        assert!(
            !ids.iter().any(|i| i == word),
            "identifier `{word}` from a name reached the module as code"
        );
    }
    // the names survive exactly, as literals
    let lit = proc_macro2::Literal::string(&model.name).to_string();
    assert!(src.contains(&lit), "ROBOT_NAME literal missing");
}

#[test]
fn d10_robot_names_that_are_rust_items_give_a_valid_type() {
    for name in [
        "self",
        "Self",
        "robot",
        "vector",
        "matrix",
        "generated",
        "box",
        "option",
        "default",
        "contact",
        "",
        "_",
        "9lives",
        "r#type",
    ] {
        let urdf = format!(
            r#"<robot name="{name}"><link name="base"/><joint name="j" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint><link name="arm"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link></robot>"#
        );
        let model = load_str(
            &urdf,
            Path::new("r.urdf"),
            &rbdgen_codegen::Sidecar::default(),
            None,
        )
        .unwrap();
        let src = std::panic::catch_unwind(|| emit::generate(&model).source)
            .unwrap_or_else(|_| panic!("generate panicked on robot name {name:?}"));
        let file = syn::parse_file(&src).unwrap_or_else(|e| panic!("{name:?}: {e}"));
        let ty = emit::camel(name);
        assert!(
            syn::parse_str::<syn::Ident>(&ty).is_ok(),
            "{name:?} -> type {ty:?} is not an identifier"
        );
        let structs: Vec<String> = file
            .items
            .iter()
            .filter_map(|i| match i {
                syn::Item::Struct(s) => Some(s.ident.to_string()),
                _ => None,
            })
            .collect();
        let mut sorted = structs.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(
            sorted.len(),
            structs.len(),
            "{name:?}: clashing types {structs:?}"
        );
    }
}

/// Every strict, reserved and edition-2024 keyword of Rust.
const KEYWORDS: [&str; 52] = [
    "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn", "for",
    "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return",
    "self", "Self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use", "where",
    "while", "async", "await", "dyn", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "typeof", "unsized", "virtual", "yield", "try", "gen",
];

#[test]
fn d7_module_names_are_identifiers_for_any_file_stem() {
    let mut stems: Vec<String> = KEYWORDS.iter().map(|k| k.to_string()).collect();
    stems.extend(
        [
            "", "_", "__", "9lives", "my robot", "a-b", "UPPER", "é", "日本", "r#type", "x.y",
            "self_", "type_", ".hidden",
        ]
        .map(String::from),
    );
    for stem in stems {
        let name = module_name(Path::new(&format!("models/{stem}.urdf")));
        let ok = syn::parse_str::<syn::Ident>(&name).is_ok()
            && !name.starts_with("r#")
            && name != "_"
            && name
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
        assert!(ok, "{stem:?} -> module {name:?}");
        // `include_robot!(name)` and `$crate::robots::name::Generated` both parse
        syn::parse_str::<syn::Path>(&format!("crate::robots::{name}::Generated"))
            .unwrap_or_else(|e| panic!("{stem:?} -> {name:?}: {e}"));
    }
    assert_eq!(module_name(Path::new("models/type.urdf")), "type_");
    assert_eq!(
        module_name(Path::new("models/mini_cheetah.urdf")),
        "mini_cheetah"
    );
}
