//! Bearer tokens: parsed from a token file, matched in constant time, never logged.
//!
//! The file has one token per line, `NAME TOKEN` or `TOKEN` alone (then the name is
//! `token-LINE`); blank lines and lines starting with `#` are skipped. The name is
//! the principal its requests act as: handles and quotas are per name. A token is
//! 16 to 512 printable ASCII characters without spaces.

use subtle::ConstantTimeEq;

use crate::principal::Principal;

/// Shortest token accepted [characters].
pub const MIN_TOKEN_CHARS: usize = 16;
/// Longest token accepted [characters].
pub const MAX_TOKEN_CHARS: usize = 512;

/// The server's tokens.
#[derive(Clone)]
pub struct Tokens {
    entries: Vec<(Principal, Vec<u8>)>,
}

impl std::fmt::Debug for Tokens {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // The names only: tokens never reach a log.
        f.debug_struct("Tokens").field("names", &self.entries.iter().map(|(p, _)| &p.0).collect::<Vec<_>>()).finish()
    }
}

impl Tokens {
    /// Parses a token file's text; the error names the line and what is wrong, never
    /// the token.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut entries: Vec<(Principal, Vec<u8>)> = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let n = i + 1;
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let parts: Vec<&str> = line.split_whitespace().collect();
            let (name, token) = match parts.as_slice() {
                [t] => (format!("token-{n}"), *t),
                [name, t] => (name.to_string(), *t),
                _ => return Err(format!("line {n}: expected `NAME TOKEN` or `TOKEN`, found {} words", parts.len())),
            };
            if !(MIN_TOKEN_CHARS..=MAX_TOKEN_CHARS).contains(&token.len()) || !token.bytes().all(|b| b.is_ascii_graphic()) {
                return Err(format!(
                    "line {n}: a token must be {MIN_TOKEN_CHARS} to {MAX_TOKEN_CHARS} printable ASCII characters (this one has {})",
                    token.len()
                ));
            }
            if name.len() > 64 || !name.bytes().all(|b| b.is_ascii_alphanumeric() || b"-_.@".contains(&b)) {
                return Err(format!("line {n}: a name must be 1 to 64 characters of letters, digits, - _ . @"));
            }
            if entries.iter().any(|(p, _)| p.0 == name) {
                return Err(format!("line {n}: the name {name} appears twice"));
            }
            if entries.iter().any(|(_, t)| bool::from(t.as_slice().ct_eq(token.as_bytes()))) {
                return Err(format!("line {n}: this token is already given to another name"));
            }
            entries.push((Principal(name), token.as_bytes().to_vec()));
        }
        if entries.is_empty() {
            return Err("no tokens: the file has no token lines".into());
        }
        Ok(Tokens { entries })
    }

    /// The principal a presented token belongs to. Every entry is compared, each in
    /// constant time, so the time taken says nothing about which entry or how many
    /// leading bytes matched.
    pub fn principal(&self, presented: &[u8]) -> Option<Principal> {
        let mut found = None;
        for (p, t) in &self.entries {
            if bool::from(t.as_slice().ct_eq(presented)) {
                found = Some(p.clone());
            }
        }
        found
    }

    /// How many tokens.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether there are none (never, once parsed).
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_token_file_names_principals_and_refuses_bad_lines() {
        let t = Tokens::parse("# team\nalice 0123456789abcdef0123\n\nfedcba9876543210fedc\n").unwrap();
        assert_eq!(t.principal(b"0123456789abcdef0123"), Some(Principal("alice".into())));
        assert_eq!(t.principal(b"fedcba9876543210fedc"), Some(Principal("token-4".into())));
        assert_eq!(t.principal(b"0123456789abcdef012"), None);
        assert_eq!(t.principal(b""), None);
        assert!(!format!("{t:?}").contains("0123456789"), "tokens never reach a log");
        let short = Tokens::parse("bob short").unwrap_err();
        assert!(short.contains("line 1") && short.contains("16 to 512") && !short.contains("short"), "{short}");
        assert!(Tokens::parse("a b c").unwrap_err().contains("3 words"));
        assert!(Tokens::parse("a 0123456789abcdef\na 0123456789abcdeg").unwrap_err().contains("twice"));
        assert!(Tokens::parse("a 0123456789abcdef\nb 0123456789abcdef").unwrap_err().contains("another name"));
        assert!(Tokens::parse("# nothing\n").unwrap_err().contains("no tokens"));
    }
}
