//! A reader for the RON syntax that keeps the source position of every value.
//!
//! Why not `ron::Value`: the `ron` crate's data model drops positions, and a task author needs
//! `file:line:col` on every semantic error (an unknown node, a parameter out of range), not only on
//! syntax errors. This reader accepts the subset of RON that task files use: named structs
//! `Name(field: v, ...)`, named tuples `Name(v, ...)`, unit names `Name`, tuples `(a, b)`,
//! anonymous structs `(field: v)` (name ""), lists
//! `[a, b]`, maps `{"k": v}`, strings with the usual escapes, integers, floats, `true`/`false`, line
//! and block comments, trailing commas. The tests check that every file it accepts is also valid RON
//! for the `ron` crate (`ron::Value`), and that syntax errors are rejected by both.
//!
//! Limits, so that hostile input gives an error and not a stack overflow or a long stall: nesting
//! at most [`MAX_DEPTH`] levels, input at most [`MAX_BYTES`] bytes.

/// Deepest nesting accepted (a 10,000-deep file is an error, not a stack overflow).
pub const MAX_DEPTH: usize = 128;
/// Largest input accepted, bytes (task files are a few kB).
pub const MAX_BYTES: usize = 1 << 20;

/// A position in the source: 1-based line and column (columns count characters), and byte offset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Pos {
    /// Line, 1-based.
    pub line: u32,
    /// Column, 1-based, in characters.
    pub col: u32,
    /// Byte offset.
    pub offset: usize,
}

/// A value with the position where it starts.
#[derive(Clone, Debug, PartialEq)]
pub struct Spanned {
    /// Where the value starts.
    pub pos: Pos,
    /// The value.
    pub value: Val,
}

/// A RON value (positions kept on every nested value and field name).
#[derive(Clone, Debug, PartialEq)]
pub enum Val {
    /// `true` / `false`.
    Bool(bool),
    /// An integer literal.
    Int(i64),
    /// A float literal (has a `.` or an exponent).
    Float(f64),
    /// A string literal.
    Str(String),
    /// A bare name: a unit struct, an enum variant, `None`.
    Ident(String),
    /// `Name(field: v, ...)`.
    Struct(String, Vec<Field>),
    /// `Name(v, ...)` (includes `Some(v)`).
    NamedTuple(String, Vec<Spanned>),
    /// `(v, ...)`.
    Tuple(Vec<Spanned>),
    /// `[v, ...]`.
    List(Vec<Spanned>),
    /// `{k: v, ...}`.
    Map(Vec<(Spanned, Spanned)>),
}

/// `name: value` inside a named struct.
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    /// Position of the field name.
    pub pos: Pos,
    /// The field name.
    pub name: String,
    /// The value.
    pub value: Spanned,
}

impl Val {
    /// A short description of the value's kind, for "expected X, found Y" messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Val::Bool(_) => "a boolean",
            Val::Int(_) => "an integer",
            Val::Float(_) => "a float",
            Val::Str(_) => "a string",
            Val::Ident(_) => "a name",
            Val::Struct(..) => "a struct",
            Val::NamedTuple(..) => "a named tuple",
            Val::Tuple(_) => "a tuple",
            Val::List(_) => "a list",
            Val::Map(_) => "a map",
        }
    }
}

impl Spanned {
    /// The position of the value at `path` (`human.path[2].t_s`: fields by name, list and tuple
    /// items by index), or of its deepest ancestor that is written (a defaulted field is not);
    /// for errors found after deserialising (serde keeps no positions).
    pub fn locate(&self, path: &str) -> Pos {
        let mut here = self;
        for seg in path.split('.') {
            let (name, indices) = match seg.find('[') {
                Some(i) => (&seg[..i], &seg[i..]),
                None => (seg, ""),
            };
            if !name.is_empty() {
                let fields = match &here.value {
                    Val::Struct(_, f) => f,
                    _ => return here.pos,
                };
                match fields.iter().find(|f| f.name == name) {
                    Some(f) => here = &f.value,
                    None => return here.pos,
                }
            }
            for ix in indices.split(']').filter(|x| !x.is_empty()) {
                let Ok(i) = ix.trim_start_matches('[').parse::<usize>() else {
                    return here.pos;
                };
                let items = match &here.value {
                    Val::List(v) | Val::Tuple(v) | Val::NamedTuple(_, v) => v,
                    _ => return here.pos,
                };
                match items.get(i) {
                    Some(v) => here = v,
                    None => return here.pos,
                }
            }
        }
        here.pos
    }
}

/// A hint for a character that looks like an ASCII one (a typographic quote, a Cyrillic letter):
/// `(the Cyrillic letter a, U+0430, which looks like `a`: write the ASCII `a`)`.
pub fn lookalike_hint(c: char) -> Option<String> {
    lookalike(c).map(|(name, ascii)| {
        format!(
            "({name}, U+{:04X}, which looks like `{ascii}`: write the ASCII `{ascii}`)",
            u32::from(c)
        )
    })
}

/// A syntax error with its position.
#[derive(Clone, Debug, PartialEq)]
pub struct SyntaxError {
    /// Where.
    pub pos: Pos,
    /// What.
    pub message: String,
}

/// Whether the first token of `src` (after a byte-order mark, whitespace and comments) is the
/// name `ident`: how a task file (`Tree(...)`) or a scenario (`Scenario(...)`) begins. A file that
/// does not is not parsed, and nothing of it is quoted in messages.
pub fn begins_with_ident(src: &str, ident: &str) -> bool {
    let src = src.strip_prefix('\u{feff}').unwrap_or(src);
    let mut p = Parser {
        src,
        bytes: src.as_bytes(),
        i: 0,
        line: 1,
        col: 1,
        depth: 0,
        nonfinite: false,
    };
    if p.skip_ws().is_err() {
        return false;
    }
    let rest = &src[p.i..];
    rest.starts_with(ident)
        && !rest[ident.len()..]
            .bytes()
            .next()
            .is_some_and(|c| c == b'_' || c.is_ascii_alphanumeric())
}

/// Parse one RON value (the whole input, trailing whitespace and comments allowed; a leading
/// byte-order mark is skipped).
pub fn parse(src: &str) -> Result<Spanned, SyntaxError> {
    parse_with(src, false)
}

/// As [`parse`], but `inf` and `NaN` read as floats (as the `ron` crate reads them): for locating
/// values in files that serde has already accepted (scenarios), whose range checks come after.
pub fn parse_positions(src: &str) -> Result<Spanned, SyntaxError> {
    parse_with(src, true)
}

fn parse_with(src: &str, nonfinite: bool) -> Result<Spanned, SyntaxError> {
    let bom = if src.starts_with('\u{feff}') {
        '\u{feff}'.len_utf8()
    } else {
        0
    };
    if src.len() > MAX_BYTES {
        return Err(SyntaxError {
            pos: Pos {
                line: 1,
                col: 1,
                offset: 0,
            },
            message: format!(
                "the file is {:.1} MB; task files are limited to {} kB (split it into subtrees)",
                src.len() as f64 / 1e6,
                MAX_BYTES / 1024
            ),
        });
    }
    let mut p = Parser {
        src,
        bytes: src.as_bytes(),
        i: bom,
        line: 1,
        col: 1,
        depth: 0,
        nonfinite,
    };
    p.skip_ws()?;
    // RON allows `#![enable(...)]` attributes; task files do not use them.
    if p.peek() == Some(b'#') {
        return Err(p.err_here("attributes (`#![...]`) are not used in task files"));
    }
    let v = p.value()?;
    p.skip_ws()?;
    if p.i < p.bytes.len() {
        return Err(p.err_here("unexpected text after the end of the value"));
    }
    Ok(v)
}

struct Parser<'a> {
    src: &'a str,
    bytes: &'a [u8],
    i: usize,
    line: u32,
    col: u32,
    depth: usize,
    /// `inf` and `NaN` are floats.
    nonfinite: bool,
}

impl Parser<'_> {
    fn pos(&self) -> Pos {
        Pos {
            line: self.line,
            col: self.col,
            offset: self.i,
        }
    }
    fn err_here(&self, m: &str) -> SyntaxError {
        SyntaxError {
            pos: self.pos(),
            message: m.to_string(),
        }
    }
    fn peek(&self) -> Option<u8> {
        self.bytes.get(self.i).copied()
    }
    fn bump(&mut self) -> Option<char> {
        let c = self.src[self.i..].chars().next()?;
        self.i += c.len_utf8();
        if c == '\n' {
            self.line += 1;
            self.col = 1;
        } else {
            self.col += 1;
        }
        Some(c)
    }
    fn skip_ws(&mut self) -> Result<(), SyntaxError> {
        loop {
            match self.peek() {
                Some(b' ' | b'\t' | b'\n' | b'\r') => {
                    self.bump();
                }
                Some(b'/') if self.bytes.get(self.i + 1) == Some(&b'/') => {
                    while let Some(c) = self.peek() {
                        if c == b'\n' {
                            break;
                        }
                        self.bump();
                    }
                }
                Some(b'/') if self.bytes.get(self.i + 1) == Some(&b'*') => {
                    let start = self.pos();
                    self.bump();
                    self.bump();
                    let mut nest = 1usize;
                    loop {
                        match self.peek() {
                            None => {
                                return Err(SyntaxError {
                                    pos: start,
                                    message: "unterminated block comment".into(),
                                });
                            }
                            Some(b'*') if self.bytes.get(self.i + 1) == Some(&b'/') => {
                                self.bump();
                                self.bump();
                                nest -= 1;
                                if nest == 0 {
                                    break;
                                }
                            }
                            Some(b'/') if self.bytes.get(self.i + 1) == Some(&b'*') => {
                                self.bump();
                                self.bump();
                                nest += 1;
                            }
                            _ => {
                                self.bump();
                            }
                        }
                    }
                }
                _ => return Ok(()),
            }
        }
    }
    fn expect(&mut self, c: u8, what: &str) -> Result<(), SyntaxError> {
        self.skip_ws()?;
        if self.peek() == Some(c) {
            self.bump();
            Ok(())
        } else {
            Err(self.err_found(what))
        }
    }
    fn err_found(&self, expected: &str) -> SyntaxError {
        let c = self.src[self.i..].chars().next();
        let found = match c {
            None => "the end of the file".to_string(),
            Some(c) => format!("`{c}`"),
        };
        let hint = c
            .and_then(lookalike_hint)
            .map_or(String::new(), |h| format!(" {h}"));
        self.err_here(&format!("expected {expected}, found {found}{hint}"))
    }
    fn enter(&mut self) -> Result<(), SyntaxError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(self.err_here(&format!(
                "nesting deeper than {MAX_DEPTH} levels (use subtrees to structure large trees)"
            )));
        }
        Ok(())
    }
    fn value(&mut self) -> Result<Spanned, SyntaxError> {
        self.skip_ws()?;
        let pos = self.pos();
        let value = match self.peek() {
            None => return Err(self.err_found("a value")),
            Some(b'"') => Val::Str(self.string()?),
            Some(b'[') => {
                self.enter()?;
                self.bump();
                let items = self.seq(b']')?;
                self.depth -= 1;
                Val::List(items)
            }
            Some(b'(') => {
                // A tuple `(a, b)`, or an anonymous struct `(x: 1)` (a struct with an empty name).
                self.enter()?;
                self.bump();
                let v = match self.named(String::new())? {
                    Val::NamedTuple(_, items) => Val::Tuple(items),
                    other => other,
                };
                self.depth -= 1;
                v
            }
            Some(b'{') => {
                self.enter()?;
                self.bump();
                let m = self.map()?;
                self.depth -= 1;
                Val::Map(m)
            }
            Some(c) if c == b'-' || c == b'+' || c == b'.' || c.is_ascii_digit() => {
                self.number()?
            }
            Some(c) if c == b'_' || c.is_ascii_alphabetic() => {
                let name = self.ident();
                match name.as_str() {
                    "true" => Val::Bool(true),
                    "false" => Val::Bool(false),
                    "inf" | "NaN" if self.nonfinite => Val::Float(if name == "inf" {
                        f64::INFINITY
                    } else {
                        f64::NAN
                    }),
                    "inf" | "NaN" => {
                        return Err(SyntaxError {
                            pos,
                            message: format!(
                                "`{name}` is not accepted: every number must be finite"
                            ),
                        });
                    }
                    _ => {
                        self.skip_ws()?;
                        if self.peek() == Some(b'(') {
                            self.enter()?;
                            self.bump();
                            let v = self.named(name)?;
                            self.depth -= 1;
                            v
                        } else {
                            Val::Ident(name)
                        }
                    }
                }
            }
            Some(_) => return Err(self.err_found("a value")),
        };
        Ok(Spanned { pos, value })
    }
    fn ident(&mut self) -> String {
        let start = self.i;
        while let Some(c) = self.peek() {
            if c == b'_' || c.is_ascii_alphanumeric() {
                self.bump();
            } else {
                break;
            }
        }
        self.src[start..self.i].to_string()
    }
    /// After `Name(`: a struct if the first item is `ident :`, else a named tuple.
    fn named(&mut self, name: String) -> Result<Val, SyntaxError> {
        self.skip_ws()?;
        let save = (self.i, self.line, self.col);
        let is_struct = if self
            .peek()
            .is_some_and(|c| c == b'_' || c.is_ascii_alphabetic())
        {
            self.ident();
            self.skip_ws()?;
            let colon = self.peek() == Some(b':');
            (self.i, self.line, self.col) = save;
            colon
        } else {
            false
        };
        if !is_struct {
            return Ok(Val::NamedTuple(name, self.seq(b')')?));
        }
        let mut fields: Vec<Field> = Vec::new();
        loop {
            self.skip_ws()?;
            if self.peek() == Some(b')') {
                self.bump();
                return Ok(Val::Struct(name, fields));
            }
            let pos = self.pos();
            if !self
                .peek()
                .is_some_and(|c| c == b'_' || c.is_ascii_alphabetic())
            {
                return Err(self.err_found("a field name or `)`"));
            }
            let fname = self.ident();
            if let Some(first) = fields.iter().find(|f| f.name == fname) {
                return Err(SyntaxError {
                    pos,
                    message: format!(
                        "field `{fname}` given twice (first at line {}, column {})",
                        first.pos.line, first.pos.col
                    ),
                });
            }
            self.expect(b':', "`:` after the field name")?;
            let value = self.value()?;
            fields.push(Field {
                pos,
                name: fname,
                value,
            });
            self.skip_ws()?;
            match self.peek() {
                Some(b',') => {
                    self.bump();
                }
                Some(b')') => {}
                _ => return Err(self.err_found("`,` or `)`")),
            }
        }
    }
    fn seq(&mut self, close: u8) -> Result<Vec<Spanned>, SyntaxError> {
        let mut items = Vec::new();
        let closing = if close == b']' {
            "`,` or `]`"
        } else {
            "`,` or `)`"
        };
        loop {
            self.skip_ws()?;
            if self.peek() == Some(close) {
                self.bump();
                return Ok(items);
            }
            items.push(self.value()?);
            self.skip_ws()?;
            match self.peek() {
                Some(b',') => {
                    self.bump();
                }
                Some(c) if c == close => {}
                _ => return Err(self.err_found(closing)),
            }
        }
    }
    fn map(&mut self) -> Result<Vec<(Spanned, Spanned)>, SyntaxError> {
        let mut items = Vec::new();
        loop {
            self.skip_ws()?;
            if self.peek() == Some(b'}') {
                self.bump();
                return Ok(items);
            }
            let k = self.value()?;
            self.expect(b':', "`:` after the map key")?;
            let v = self.value()?;
            items.push((k, v));
            self.skip_ws()?;
            match self.peek() {
                Some(b',') => {
                    self.bump();
                }
                Some(b'}') => {}
                _ => return Err(self.err_found("`,` or `}`")),
            }
        }
    }
    fn string(&mut self) -> Result<String, SyntaxError> {
        let start = self.pos();
        self.bump();
        let mut out = String::new();
        loop {
            let Some(c) = self.bump() else {
                return Err(SyntaxError {
                    pos: start,
                    message: "unterminated string".into(),
                });
            };
            match c {
                '"' => return Ok(out),
                '\\' => {
                    let e = self.pos();
                    match self.bump() {
                        Some('n') => out.push('\n'),
                        Some('t') => out.push('\t'),
                        Some('r') => out.push('\r'),
                        Some('0') => out.push('\0'),
                        Some('\\') => out.push('\\'),
                        Some('"') => out.push('"'),
                        Some('\'') => out.push('\''),
                        _ => {
                            return Err(SyntaxError {
                                pos: e,
                                message: "unknown escape in string (use \\n, \\t, \\\\ or \\\")"
                                    .into(),
                            });
                        }
                    }
                }
                c => out.push(c),
            }
        }
    }
    fn number(&mut self) -> Result<Val, SyntaxError> {
        let pos = self.pos();
        let start = self.i;
        if matches!(self.peek(), Some(b'-' | b'+')) {
            self.bump();
        }
        let mut float = false;
        while let Some(c) = self.peek() {
            match c {
                b'0'..=b'9' | b'_' => {}
                b'.' => {
                    float = true;
                }
                b'e' | b'E' => {
                    float = true;
                    self.bump();
                    if matches!(self.peek(), Some(b'-' | b'+')) {
                        self.bump();
                    }
                    continue;
                }
                _ => break,
            }
            self.bump();
        }
        let text: String = self.src[start..self.i]
            .chars()
            .filter(|c| *c != '_')
            .collect();
        let bad = || SyntaxError {
            pos,
            message: format!("malformed number `{}`", &text),
        };
        if self.peek().is_some_and(|c| c.is_ascii_alphabetic()) {
            let mut end = self.i;
            while end < self.bytes.len()
                && (self.bytes[end].is_ascii_alphanumeric() || self.bytes[end] == b'_')
            {
                end += 1;
            }
            let word = &self.src[start..end];
            let digits = word.trim_start_matches(['-', '+']);
            if self.nonfinite && matches!(digits, "inf" | "NaN") {
                while self.i < end {
                    self.bump();
                }
                let v = if digits == "NaN" {
                    f64::NAN
                } else {
                    f64::INFINITY
                };
                return Ok(Val::Float(if word.starts_with('-') { -v } else { v }));
            }
            if matches!(digits, "inf" | "NaN" | "infinity" | "nan") {
                return Err(SyntaxError {
                    pos,
                    message: format!("`{word}` is not accepted: every number must be finite"),
                });
            }
            if let Some(radix) = ["0x", "0b", "0o"].iter().find(|r| digits.starts_with(**r)) {
                let base = match *radix {
                    "0x" => "hexadecimal",
                    "0b" => "binary",
                    _ => "octal",
                };
                return Err(SyntaxError {
                    pos,
                    message: format!(
                        "`{word}` is a {base} literal: task files take decimal numbers"
                    ),
                });
            }
            return Err(SyntaxError {
                pos,
                message: format!(
                    "`{word}` is not a number: units go in the parameter name (`timeout_s: 2.0`), not after the value"
                ),
            });
        }
        if float {
            let v: f64 = text.parse().map_err(|_| bad())?;
            if !v.is_finite() {
                return Err(SyntaxError {
                    pos,
                    message: format!("`{text}` is not a finite number"),
                });
            }
            Ok(Val::Float(v))
        } else {
            text.parse::<i64>().map(Val::Int).map_err(|_| bad())
        }
    }
}

/// Characters that look like ASCII ones and are often pasted from documents: typographic quotes
/// and dashes, Cyrillic and Greek letters, unusual spaces. Their name, and the ASCII character meant.
fn lookalike(c: char) -> Option<(&'static str, char)> {
    Some(match c {
        '\u{201C}' | '\u{201D}' | '\u{201E}' | '\u{00AB}' | '\u{00BB}' | '\u{FF02}' => {
            ("a typographic double quote", '"')
        }
        '\u{2018}' | '\u{2019}' | '\u{201A}' => ("a typographic single quote", '\''),
        '\u{2010}'..='\u{2015}' | '\u{2212}' => ("a dash", '-'),
        '\u{00A0}' | '\u{2000}'..='\u{200B}' | '\u{202F}' | '\u{FEFF}' => ("an unusual space", ' '),
        '\u{FF1A}' => ("a full-width colon", ':'),
        '\u{FF0C}' => ("a full-width comma", ','),
        '\u{0430}' => ("the Cyrillic letter a", 'a'),
        '\u{0435}' => ("the Cyrillic letter ie", 'e'),
        '\u{043E}' => ("the Cyrillic letter o", 'o'),
        '\u{0440}' => ("the Cyrillic letter er", 'p'),
        '\u{0441}' => ("the Cyrillic letter es", 'c'),
        '\u{0443}' => ("the Cyrillic letter u", 'y'),
        '\u{0445}' => ("the Cyrillic letter ha", 'x'),
        '\u{0456}' => ("the Cyrillic letter i", 'i'),
        '\u{0410}' => ("the Cyrillic letter A", 'A'),
        '\u{0412}' => ("the Cyrillic letter VE", 'B'),
        '\u{0415}' => ("the Cyrillic letter IE", 'E'),
        '\u{041A}' => ("the Cyrillic letter KA", 'K'),
        '\u{041C}' => ("the Cyrillic letter EM", 'M'),
        '\u{041D}' => ("the Cyrillic letter EN", 'H'),
        '\u{041E}' => ("the Cyrillic letter O", 'O'),
        '\u{0420}' => ("the Cyrillic letter ER", 'P'),
        '\u{0421}' => ("the Cyrillic letter ES", 'C'),
        '\u{0422}' => ("the Cyrillic letter TE", 'T'),
        '\u{0425}' => ("the Cyrillic letter HA", 'X'),
        '\u{03BF}' => ("the Greek letter omicron", 'o'),
        '\u{039F}' => ("the Greek letter Omicron", 'O'),
        '\u{0391}' => ("the Greek letter Alpha", 'A'),
        '\u{03B1}' => ("the Greek letter alpha", 'a'),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_of_nested_values() {
        let v = parse("Tree(\n  root: Seq(memory: true, children: [A, B(x: 1.5)]),\n)").unwrap();
        let Val::Struct(name, fields) = v.value else {
            panic!()
        };
        assert_eq!(name, "Tree");
        assert_eq!((fields[0].pos.line, fields[0].pos.col), (2, 3));
        let Val::Struct(_, f2) = &fields[0].value.value else {
            panic!()
        };
        let Val::List(items) = &f2[1].value.value else {
            panic!()
        };
        assert_eq!((items[1].pos.line, items[1].pos.col), (2, 41));
    }

    #[test]
    fn errors() {
        assert!(
            parse("A(x: 1, x: 2)")
                .unwrap_err()
                .message
                .contains("twice")
        );
        assert!(
            parse("A(x: 3s)")
                .unwrap_err()
                .message
                .contains("units go in")
        );
        assert!(parse("[1, 2").unwrap_err().message.contains("expected"));
        let deep = "[".repeat(10_000) + &"]".repeat(10_000);
        assert!(parse(&deep).unwrap_err().message.contains("nesting deeper"));
    }
}
