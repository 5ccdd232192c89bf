//! Function extents in Rust source, for tidy's function-length rule: a
//! small lexer (comments, nested block comments, strings, raw strings, byte
//! and C strings, char literals and lifetimes, raw identifiers) and a scan
//! of its tokens for `fn NAME ... { ... }` items. `#[cfg(test)] mod NAME {
//! ... }` blocks are skipped (tests are not held to the rule).

/// A function with a body: its name and the 1-based lines of its `fn`
/// keyword and of its closing brace.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FnExtent {
    pub name: String,
    pub first: usize,
    pub last: usize,
}

impl FnExtent {
    /// Lines from the `fn` keyword to the closing brace, both included.
    pub fn lines(&self) -> usize {
        self.last - self.first + 1
    }
}

#[derive(Clone, Debug, PartialEq, Eq)]
enum Tok {
    Ident(String),
    Punct(char),
    Literal,
}

#[derive(Clone, Debug)]
struct Token {
    tok: Tok,
    line: usize,
}

/// A cursor over the source's characters that counts lines.
struct Cursor {
    chars: Vec<char>,
    at: usize,
    line: usize,
}

impl Cursor {
    fn peek(&self, ahead: usize) -> Option<char> {
        self.chars.get(self.at + ahead).copied()
    }

    fn bump(&mut self) -> Option<char> {
        let c = self.peek(0)?;
        self.at += 1;
        if c == '\n' {
            self.line += 1;
        }
        Some(c)
    }

    /// After an opening `"`: up to and including the closing one.
    fn string(&mut self) {
        while let Some(c) = self.bump() {
            match c {
                '\\' => {
                    self.bump();
                }
                '"' => return,
                _ => {}
            }
        }
    }

    /// After `r`: `#`* `"` ... `"` `#`*, if a raw string starts here.
    fn raw_string(&mut self) -> bool {
        let mut hashes = 0;
        while self.peek(hashes) == Some('#') {
            hashes += 1;
        }
        if self.peek(hashes) != Some('"') {
            return false;
        }
        for _ in 0..=hashes {
            self.bump();
        }
        while let Some(c) = self.bump() {
            if c == '"' && (0..hashes).all(|k| self.peek(k) == Some('#')) {
                for _ in 0..hashes {
                    self.bump();
                }
                return true;
            }
        }
        true
    }

    /// After `/*`: up to and including the matching `*/` (they nest).
    fn block_comment(&mut self) {
        let mut depth = 1;
        while depth > 0 {
            match (self.bump(), self.peek(0)) {
                (None, _) => return,
                (Some('/'), Some('*')) => {
                    self.bump();
                    depth += 1;
                }
                (Some('*'), Some('/')) => {
                    self.bump();
                    depth -= 1;
                }
                _ => {}
            }
        }
    }

    /// At `'`: a char literal (skipped, true) or a lifetime's quote (false,
    /// nothing consumed).
    fn char_literal(&mut self) -> bool {
        match (self.peek(1), self.peek(2)) {
            (Some('\\'), _) => {
                self.bump();
                self.bump();
                self.bump(); // the escaped character
                while let Some(c) = self.bump() {
                    if c == '\'' {
                        break;
                    }
                }
                true
            }
            (Some(_), Some('\'')) => {
                for _ in 0..3 {
                    self.bump();
                }
                true
            }
            _ => false,
        }
    }

    fn ident(&mut self) -> String {
        let mut s = String::new();
        while let Some(c) = self.peek(0).filter(|c| c.is_alphanumeric() || *c == '_') {
            s.push(c);
            self.bump();
        }
        s
    }
}

fn ident_start(c: char) -> bool {
    c.is_alphabetic() || c == '_'
}

/// The tokens of `src` that matter for finding items: identifiers and
/// punctuation, literals as one opaque token, no comments.
fn lex(src: &str) -> Vec<Token> {
    let mut cur = Cursor {
        chars: src.chars().collect(),
        at: 0,
        line: 1,
    };
    let mut out = Vec::new();
    while let Some(c) = cur.peek(0) {
        let line = cur.line;
        let mut push = |tok| out.push(Token { tok, line });
        match c {
            _ if c.is_whitespace() => {
                cur.bump();
            }
            '/' if cur.peek(1) == Some('/') => {
                while cur.peek(0).is_some_and(|c| c != '\n') {
                    cur.bump();
                }
            }
            '/' if cur.peek(1) == Some('*') => {
                cur.bump();
                cur.bump();
                cur.block_comment();
            }
            '"' => {
                cur.bump();
                cur.string();
                push(Tok::Literal);
            }
            '\'' => {
                if cur.char_literal() {
                    push(Tok::Literal);
                } else {
                    cur.bump();
                    push(Tok::Punct('\''));
                }
            }
            _ if c.is_ascii_digit() => {
                while cur.peek(0).is_some_and(|c| c.is_alphanumeric() || c == '_')
                    || (cur.peek(0) == Some('.') && cur.peek(1).is_some_and(|d| d.is_ascii_digit()))
                {
                    cur.bump();
                }
                push(Tok::Literal);
            }
            _ if ident_start(c) => {
                let word = cur.ident();
                let raw_prefix = matches!(word.as_str(), "r" | "br" | "cr");
                if raw_prefix && cur.raw_string() {
                    push(Tok::Literal);
                } else if word == "r"
                    && cur.peek(0) == Some('#')
                    && cur.peek(1).is_some_and(ident_start)
                {
                    cur.bump();
                    push(Tok::Ident(format!("r#{}", cur.ident())));
                } else {
                    // `b"..."`, `c"..."`, `b'x'`: the literal follows as its own token
                    push(Tok::Ident(word));
                }
            }
            _ => {
                cur.bump();
                push(Tok::Punct(c));
            }
        }
    }
    out
}

fn is_ident(t: Option<&Token>, word: &str) -> bool {
    matches!(t, Some(Token { tok: Tok::Ident(w), .. }) if w == word)
}

fn is_punct(t: Option<&Token>, c: char) -> bool {
    matches!(t, Some(Token { tok: Tok::Punct(p), .. }) if *p == c)
}

/// The index of the token closing the bracket opened at `open` (or the
/// last token if it is never closed).
fn matching(toks: &[Token], open: usize) -> usize {
    let mut depth = 0i64;
    for (k, t) in toks.iter().enumerate().skip(open) {
        match t.tok {
            Tok::Punct('{' | '(' | '[') => depth += 1,
            Tok::Punct('}' | ')' | ']') => {
                depth -= 1;
                if depth == 0 {
                    return k;
                }
            }
            _ => {}
        }
    }
    toks.len() - 1
}

/// At `#` of `#[cfg(test)]`: the index after the `mod NAME { ... }` it
/// marks (further attributes and a visibility allowed between), if any.
fn skip_test_module(toks: &[Token], at: usize) -> Option<usize> {
    let words = ["#", "[", "cfg", "(", "test", ")", "]"];
    let marked = words.iter().enumerate().all(|(k, w)| {
        let t = toks.get(at + k);
        match w.chars().next() {
            Some(c) if !c.is_alphabetic() => is_punct(t, c),
            _ => is_ident(t, w),
        }
    });
    if !marked {
        return None;
    }
    let mut k = at + words.len();
    loop {
        if is_punct(toks.get(k), '#') && is_punct(toks.get(k + 1), '[') {
            k = matching(toks, k + 1) + 1;
        } else if is_ident(toks.get(k), "pub") {
            k += 1;
            if is_punct(toks.get(k), '(') {
                k = matching(toks, k) + 1;
            }
        } else {
            break;
        }
    }
    let opens = is_ident(toks.get(k), "mod") && is_punct(toks.get(k + 2), '{');
    opens.then(|| matching(toks, k + 2) + 1)
}

/// Every function with a body in `src` (nested ones too, each on its own),
/// outside `#[cfg(test)]` modules.
pub fn fn_extents(src: &str) -> Vec<FnExtent> {
    let toks = lex(src);
    let mut out = Vec::new();
    let mut i = 0;
    while i < toks.len() {
        if let Some(next) = skip_test_module(&toks, i) {
            i = next;
            continue;
        }
        let name = match toks.get(i + 1).map(|t| &t.tok) {
            Some(Tok::Ident(name)) if is_ident(toks.get(i), "fn") => Some(name),
            _ => None,
        };
        // only after `fn NAME`: the body search scans ahead
        if let Some((name, open)) = name.and_then(|n| Some((n, body_start(&toks, i + 2)?))) {
            let close = matching(&toks, open);
            out.push(FnExtent {
                name: name.clone(),
                first: toks[i].line,
                last: toks[close].line,
            });
        }
        i += 1;
    }
    out
}

/// From the token after a function's name: the index of its body's `{`
/// (the first outside parentheses and brackets), or `None` at a `;` (a
/// declaration without a body).
fn body_start(toks: &[Token], from: usize) -> Option<usize> {
    let mut depth = 0i64;
    for (k, t) in toks.iter().enumerate().skip(from) {
        match t.tok {
            Tok::Punct('(' | '[') => depth += 1,
            Tok::Punct(')' | ']') => depth -= 1,
            Tok::Punct(';') if depth == 0 => return None,
            Tok::Punct('{') if depth == 0 => return Some(k),
            _ => {}
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `(name, lines)` of every function found.
    fn found(src: &str) -> Vec<(String, usize)> {
        fn_extents(src)
            .into_iter()
            .map(|f| (f.name.clone(), f.lines()))
            .collect()
    }

    fn pairs(expected: &[(&str, usize)]) -> Vec<(String, usize)> {
        expected.iter().map(|(n, l)| (n.to_string(), *l)).collect()
    }

    #[test]
    fn braces_in_strings_chars_and_comments_are_not_code() {
        let src = r#"fn a() {
    let s = "}{ fn fake() { \" }";
    let c = '}';
    let d = '{';
    let e = '\'';
    let u = '\u{7d}';
    // } fn fake2() {
    /* } /* nested } */ fn fake3() { */
    let b = b'}';
    let bs = b"}";
}
fn b() {}
"#;
        assert_eq!(found(src), pairs(&[("a", 11), ("b", 1)]));
    }

    #[test]
    fn raw_strings_with_hashes_and_quotes() {
        let src = "fn a() {\n    let s = r##\"}\"# fn x() {\"##;\n    let t = r\"{\";\n    let u = br#\"}\"#;\n}\nfn b() {\n}\n";
        assert_eq!(found(src), pairs(&[("a", 5), ("b", 2)]));
    }

    #[test]
    fn lifetimes_are_not_char_literals() {
        let src = "fn a<'a, 'b: 'a>(x: &'a str, y: &'b str) -> &'a str {\n    'outer: loop { break 'outer; }\n    x\n}\nfn b() {}\n";
        assert_eq!(found(src), pairs(&[("a", 4), ("b", 1)]));
    }

    #[test]
    fn declarations_fn_types_and_nested_functions() {
        let src = "trait T {\n    fn decl(&self) -> [u8; 3];\n    fn with_default(&self) {\n    }\n}\n\
                   fn apply(f: fn(u8) -> u8, g: impl Fn() -> u8) -> u8 where u8: Copy {\n    fn inner() {}\n    f(g())\n}\n";
        assert_eq!(
            found(src),
            pairs(&[("with_default", 2), ("apply", 4), ("inner", 1)])
        );
    }

    #[test]
    fn test_modules_and_raw_identifiers() {
        let src = "fn r#match() {\n}\n#[cfg(test)]\n#[allow(unused)]\nmod tests {\n    fn long_test() {\n    }\n}\nfn after() {}\n";
        assert_eq!(found(src), pairs(&[("r#match", 2), ("after", 1)]));
    }

    #[test]
    fn unterminated_input_does_not_panic() {
        for src in [
            "fn a() { \"",
            "fn a() { /* ",
            "fn a() { '",
            "fn a() { r#\"",
            "fn a() {",
        ] {
            let _ = fn_extents(src);
        }
    }
}
