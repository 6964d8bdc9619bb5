//! Expressions of the coordinate and named parameters, parsed once into a
//! postfix program and evaluated over [`Jet`]s in one pass: the value and
//! its first two derivatives along the coordinate, in time linear in the
//! program's length.
//!
//! Grammar (the usual precedence: `^` binds tighter than a sign, and to the
//! right, so −q² = −(q²), 2^−1 = ½ and a^b^c = a^(b^c)):
//!
//! ```text
//! sum     = product (("+" | "-") product)*
//! product = signed (("*" | "/") signed)*
//! signed  = ("+" | "-") signed | power
//! power   = atom ("^" signed)?
//! atom    = number | name | function "(" sum ("," sum)? ")" | "(" sum ")"
//! number  = digits ["." digits] [("e" | "E") ["+" | "-"] digits]
//! ```

use super::jet::{CONSTANTS, FUNCTIONS, FUNCTIONS_OF_TWO, Jet};
use crate::solver::{SolverError, SolverResult};

/// Longest expression accepted, in bytes.
pub const MAX_EXPRESSION_LEN: usize = 2000;
/// Deepest nesting accepted: parentheses, signs and powers in a row.
pub const MAX_NESTING: usize = 64;

/// One step of the postfix program.
#[derive(Debug, Clone, Copy)]
enum Op {
    /// A number, a constant or a parameter's value.
    Push(Jet),
    /// The coordinate q, as the jet (q, 1, 0).
    Coordinate,
    Unary(fn(Jet) -> Jet),
    Binary(fn(Jet, Jet) -> Jet),
}

/// An expression of the coordinate and named parameters.
#[derive(Debug, Clone)]
pub struct Expression {
    program: Vec<Op>,
    /// Deepest stack the program reaches.
    depth: usize,
}

/// Why an expression was refused: `which` is "inertia" or "potential".
pub(super) fn bad(which: &'static str, message: String) -> SolverError {
    SolverError::invalid(which, crate::solver::Condition::Expression, message)
}

impl Expression {
    /// Parses `text`; every name must be `coordinate`, a key of
    /// `parameters`, a function or a constant (an unknown name is an error
    /// naming it).
    pub fn parse(
        which: &'static str,
        text: &str,
        coordinate: &str,
        parameters: &[(String, f64)],
    ) -> SolverResult<Self> {
        if text.len() > MAX_EXPRESSION_LEN {
            return Err(bad(
                which,
                format!("is longer than {MAX_EXPRESSION_LEN} bytes"),
            ));
        }
        let tokens = lex(text).map_err(|m| bad(which, m))?;
        if tokens.is_empty() {
            return Err(bad(which, "is empty".into()));
        }
        let mut parser = Parser {
            tokens,
            pos: 0,
            nesting: 0,
            coordinate,
            parameters,
            program: Vec::new(),
        };
        parser.sum().map_err(|m| bad(which, m))?;
        if let Some((_, at)) = parser.tokens.get(parser.pos) {
            return Err(bad(which, format!("unexpected text at byte {at}")));
        }
        let program = parser.program;
        let depth = stack_depth(&program);
        Ok(Self { program, depth })
    }

    /// (f, f′, f″) at q (NaN where the expression is undefined).
    pub fn at(&self, q: f64) -> Jet {
        let mut stack: Vec<Jet> = Vec::with_capacity(self.depth);
        for op in &self.program {
            let top = match *op {
                Op::Push(j) => j,
                Op::Coordinate => Jet::variable(q),
                Op::Unary(f) => match stack.pop() {
                    Some(u) => f(u),
                    None => return Jet::nan(),
                },
                Op::Binary(f) => match (stack.pop(), stack.pop()) {
                    (Some(w), Some(u)) => f(u, w),
                    _ => return Jet::nan(),
                },
            };
            stack.push(top);
        }
        stack.pop().unwrap_or_else(Jet::nan)
    }

    /// The value at q (NaN where the expression is undefined).
    pub fn eval(&self, q: f64) -> f64 {
        self.at(q).value
    }

    /// Steps of one evaluation.
    pub fn cost(&self) -> usize {
        self.program.len()
    }
}

/// The deepest stack a well-formed program reaches.
fn stack_depth(program: &[Op]) -> usize {
    let (mut now, mut most) = (0usize, 0usize);
    for op in program {
        match op {
            Op::Push(_) | Op::Coordinate => now += 1,
            Op::Unary(_) => {}
            Op::Binary(_) => now = now.saturating_sub(1),
        }
        most = most.max(now);
    }
    most
}

#[derive(Debug, Clone, PartialEq)]
enum Token {
    Number(f64),
    Name(String),
    /// One of `+ - * / ^ ( ) ,`.
    Symbol(char),
}

/// The tokens of `text`, each with its byte offset.
fn lex(text: &str) -> Result<Vec<(Token, usize)>, String> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let start = i;
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        if c.is_ascii_digit() || c == b'.' {
            i = number_end(bytes, i);
            let n: f64 = text[start..i]
                .parse()
                .map_err(|_| format!("`{}` at byte {start} is not a number", &text[start..i]))?;
            if !n.is_finite() {
                return Err(format!("the number at byte {start} is out of range"));
            }
            out.push((Token::Number(n), start));
        } else if c.is_ascii_alphabetic() || c == b'_' {
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            out.push((Token::Name(text[start..i].to_string()), start));
        } else if b"+-*/^(),".contains(&c) {
            out.push((Token::Symbol(c as char), start));
            i += 1;
        } else {
            let shown = text[start..].chars().next().unwrap_or('?');
            return Err(format!("unexpected character `{shown}` at byte {start}"));
        }
    }
    Ok(out)
}

/// The end of the number starting at `i`: digits, a fraction, an exponent.
fn number_end(bytes: &[u8], mut i: usize) -> usize {
    let digits = |mut i: usize| {
        while i < bytes.len() && bytes[i].is_ascii_digit() {
            i += 1;
        }
        i
    };
    i = digits(i);
    if bytes.get(i) == Some(&b'.') {
        i = digits(i + 1);
    }
    if matches!(bytes.get(i), Some(b'e' | b'E')) {
        let sign = usize::from(matches!(bytes.get(i + 1), Some(b'+' | b'-')));
        if bytes.get(i + 1 + sign).is_some_and(u8::is_ascii_digit) {
            i = digits(i + 1 + sign);
        }
    }
    i
}

/// A recursive-descent parser that emits the postfix program as it goes.
struct Parser<'a> {
    tokens: Vec<(Token, usize)>,
    pos: usize,
    /// Current nesting of parentheses, signs and powers.
    nesting: usize,
    coordinate: &'a str,
    parameters: &'a [(String, f64)],
    program: Vec<Op>,
}

type Parsed = Result<(), String>;

impl Parser<'_> {
    fn peek(&self) -> Option<&Token> {
        self.tokens.get(self.pos).map(|(t, _)| t)
    }

    /// Byte offset of the next token (the text's end after the last).
    fn offset(&self) -> String {
        match self.tokens.get(self.pos) {
            Some((_, at)) => format!("at byte {at}"),
            None => "at the end".into(),
        }
    }

    /// Consumes the symbol `c` if it is next.
    fn eat(&mut self, c: char) -> bool {
        let next = self.peek() == Some(&Token::Symbol(c));
        self.pos += usize::from(next);
        next
    }

    fn expect(&mut self, c: char) -> Parsed {
        if self.eat(c) {
            Ok(())
        } else {
            Err(format!("expected `{c}` {}", self.offset()))
        }
    }

    /// Runs `f` one level deeper, refusing more than [`MAX_NESTING`] levels.
    fn nested(&mut self, f: impl FnOnce(&mut Self) -> Parsed) -> Parsed {
        if self.nesting >= MAX_NESTING {
            return Err(format!(
                "nests parentheses, signs or powers deeper than {MAX_NESTING} {}",
                self.offset()
            ));
        }
        self.nesting += 1;
        let out = f(self);
        self.nesting -= 1;
        out
    }

    fn sum(&mut self) -> Parsed {
        self.product()?;
        loop {
            if self.eat('+') {
                self.product()?;
                self.program.push(Op::Binary(|u, w| u + w));
            } else if self.eat('-') {
                self.product()?;
                self.program.push(Op::Binary(|u, w| u - w));
            } else {
                return Ok(());
            }
        }
    }

    fn product(&mut self) -> Parsed {
        self.signed()?;
        loop {
            if self.eat('*') {
                self.signed()?;
                self.program.push(Op::Binary(|u, w| u * w));
            } else if self.eat('/') {
                self.signed()?;
                self.program.push(Op::Binary(|u, w| u / w));
            } else {
                return Ok(());
            }
        }
    }

    fn signed(&mut self) -> Parsed {
        if self.eat('-') {
            self.nested(Self::signed)?;
            self.program.push(Op::Unary(|u| -u));
            Ok(())
        } else if self.eat('+') {
            self.nested(Self::signed)
        } else {
            self.power()
        }
    }

    fn power(&mut self) -> Parsed {
        self.atom()?;
        if self.eat('^') {
            self.nested(Self::signed)?;
            self.program.push(Op::Binary(Jet::pow));
        }
        Ok(())
    }

    fn atom(&mut self) -> Parsed {
        let Some((token, at)) = self.tokens.get(self.pos).cloned() else {
            return Err("ends where a number, a name or `(` belongs".into());
        };
        self.pos += 1;
        match token {
            Token::Number(n) => self.program.push(Op::Push(Jet::constant(n))),
            Token::Symbol('(') => {
                self.nested(Self::sum)?;
                self.expect(')')?;
            }
            Token::Symbol(c) => return Err(format!("unexpected `{c}` at byte {at}")),
            Token::Name(name) if self.peek() == Some(&Token::Symbol('(')) => self.call(&name)?,
            Token::Name(name) => self.name(&name)?,
        }
        Ok(())
    }

    /// `f(a)` or `f(a, b)`.
    fn call(&mut self, name: &str) -> Parsed {
        self.expect('(')?;
        if let Some((_, f)) = FUNCTIONS.iter().find(|(n, _)| *n == name) {
            self.nested(Self::sum)?;
            self.expect(')')?;
            self.program.push(Op::Unary(*f));
        } else if let Some((_, f)) = FUNCTIONS_OF_TWO.iter().find(|(n, _)| *n == name) {
            self.nested(Self::sum)?;
            self.expect(',')?;
            self.nested(Self::sum)?;
            self.expect(')')?;
            self.program.push(Op::Binary(*f));
        } else {
            return Err(format!("unknown function `{name}`"));
        }
        Ok(())
    }

    /// The coordinate, a parameter or a constant.
    fn name(&mut self, name: &str) -> Parsed {
        if name == self.coordinate {
            self.program.push(Op::Coordinate);
        } else if let Some((_, v)) = self.parameters.iter().find(|(p, _)| p == name) {
            self.program.push(Op::Push(Jet::constant(*v)));
        } else if let Some((_, v)) = CONSTANTS.iter().find(|(n, _)| *n == name) {
            self.program.push(Op::Push(Jet::constant(*v)));
        } else if FUNCTIONS.iter().any(|(n, _)| *n == name)
            || FUNCTIONS_OF_TWO.iter().any(|(n, _)| *n == name)
        {
            return Err(format!("`{name}` is a function: write {name}(…)"));
        } else {
            return Err(unknown_symbol(name, self.coordinate, self.parameters));
        }
        Ok(())
    }
}

fn unknown_symbol(name: &str, coordinate: &str, parameters: &[(String, f64)]) -> String {
    let known: Vec<&str> = parameters.iter().map(|(p, _)| p.as_str()).collect();
    format!(
        "unknown symbol `{name}`: neither the coordinate `{coordinate}` nor a parameter ({})",
        if known.is_empty() {
            "none given".into()
        } else {
            known.join(", ")
        }
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn value(text: &str, q: f64) -> f64 {
        let p = vec![("a".to_string(), 3.0)];
        Expression::parse("potential", text, "q", &p)
            .unwrap_or_else(|e| panic!("{text}: {e}"))
            .eval(q)
    }

    #[test]
    fn precedence_is_the_usual_one() {
        let q = 2.0;
        for (text, want) in [
            ("-q^2", -4.0),
            ("2^-1", 0.5),
            ("2^3^2", 512.0),
            ("1 - 2 - 3", -4.0),
            ("8 / 2 / 2", 2.0),
            ("1 + 2 * 3 ^ 2", 19.0),
            ("-a*q", -6.0),
            ("--q", 2.0),
            ("(1 + q) * a", 9.0),
            ("1.5e1 + 2E-1 + .5", 15.7),
            ("atan2(1, 0) * 2 / PI", 1.0),
            ("max(q, a) - min(q, a)", 1.0),
            ("E^0 + TAU / PI", 3.0),
        ] {
            assert!(
                (value(text, q) - want).abs() < 1e-14,
                "{text}: {}",
                value(text, q)
            );
        }
    }

    #[test]
    fn a_chain_of_products_costs_its_length() {
        let text = vec!["q"; 1000].join("*");
        let e = Expression::parse("potential", &text, "q", &[]).unwrap();
        assert_eq!(e.cost(), 1999);
        let j = e.at(1.001);
        let exact = 1.001f64.powi(1000);
        assert!((j.value / exact - 1.0).abs() < 1e-12);
        assert!((j.d1 / (1000.0 * 1.001f64.powi(999)) - 1.0).abs() < 1e-12);
        assert!((j.d2 / (999_000.0 * 1.001f64.powi(998)) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn bad_text_is_refused_with_where() {
        let p = vec![("m".to_string(), 1.0)];
        for (text, says) in [
            ("m*(q", "expected `)`"),
            ("m*", "ends where"),
            ("m q", "unexpected text at byte 2"),
            ("sin q", "`sin` is a function"),
            ("foo(q)", "unknown function `foo`"),
            ("q # 2", "unexpected character `#`"),
            ("1e999", "out of range"),
            ("atan2(q)", "expected `,`"),
            ("", "is empty"),
        ] {
            let err = Expression::parse("potential", text, "q", &p).unwrap_err();
            assert!(err.to_string().contains(says), "{text}: {err}");
        }
        let deep = "-".repeat(100) + "q";
        assert!(Expression::parse("potential", &deep, "q", &p).is_err());
        let powers = vec!["q"; 100].join("^");
        assert!(Expression::parse("potential", &powers, "q", &p).is_err());
    }
}
