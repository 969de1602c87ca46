//! Positions in a study file: byte spans (from toml's `Spanned` values and parse errors)
//! turned into `file:line:column`, and the dotted key a position belongs to, so that every
//! error about a study file names the key and the line.

use std::ops::Range;

use crate::error::MasterError;

/// The text of a study file and the name it is reported under.
#[derive(Clone, Debug)]
pub struct Source {
    /// The name shown in messages (the path as given).
    pub name: String,
    /// The TOML text.
    pub text: String,
}

impl Source {
    /// Line and column (1-based, columns in characters) of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let start = before.rfind('\n').map_or(0, |i| i + 1);
        (line, before[start..].chars().count() + 1)
    }

    /// `file:line:col: message`, for a problem at `span`.
    pub fn error(&self, span: Range<usize>, message: impl std::fmt::Display) -> MasterError {
        let (line, col) = self.line_col(span.start);
        MasterError::Config(format!("{}:{line}:{col}: {message}", self.name))
    }

    /// `file:line:col: key `a.b`: message` — a problem with the value of a key.
    pub fn key_error(
        &self,
        span: Range<usize>,
        key: &str,
        message: impl std::fmt::Display,
    ) -> MasterError {
        self.error(span, format!("key `{key}`: {message}"))
    }

    /// An error of toml's parser or deserializer, as one line naming the key it is about.
    pub fn toml_error(&self, e: &toml::de::Error) -> MasterError {
        let message = e.message().trim().replace('\n', " ");
        match e.span() {
            Some(span) => match self.key_at(span.start) {
                Some(key) => self.key_error(span, &key, message),
                None => self.error(span, message),
            },
            None => MasterError::Config(format!("{}: {message}", self.name)),
        }
    }

    /// The dotted key whose line holds `offset` (or the nearest `key =` line above it within
    /// the same table, for a value spread over several lines): `cases.grid.Crr`. Best effort
    /// (for messages): a header line gives the table itself.
    pub fn key_at(&self, offset: usize) -> Option<String> {
        let offset = offset.min(self.text.len());
        let upto_line_end = self.text[offset..]
            .find('\n')
            .map_or(self.text.len(), |i| offset + i);
        let lines: Vec<&str> = self.text[..upto_line_end].lines().collect();
        let mut key = None;
        for line in lines.iter().rev() {
            let t = line.trim_start();
            if t.starts_with('[') {
                let table = t
                    .trim_start_matches('[')
                    .split(']')
                    .next()
                    .unwrap_or("")
                    .trim();
                return Some(match key {
                    Some(k) => format!("{table}.{k}"),
                    None => table.to_string(),
                });
            }
            if key.is_none() && !t.starts_with('#') {
                if let Some((k, _)) = t.split_once('=') {
                    let k = k.trim().trim_matches('"').trim_matches('\'');
                    if !k.is_empty() && !k.contains([' ', ',', '{', '[']) {
                        key = Some(k.to_string());
                    }
                }
            }
        }
        key
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn src(text: &str) -> Source {
        Source {
            name: "s.toml".into(),
            text: text.into(),
        }
    }

    #[test]
    fn offsets_become_lines_and_columns() {
        let s = src("a = 1\nbb = \"é\"x\n");
        assert_eq!(s.line_col(0), (1, 1));
        assert_eq!(s.line_col(6), (2, 1));
        assert_eq!(s.line_col(s.text.find('x').unwrap()), (2, 9));
    }

    #[test]
    fn keys_are_found_with_their_table() {
        let text = "[study]\nfmu = \"a\"\n[cases.grid]\nCrr = [0.1,\n  0.2]\n";
        let s = src(text);
        assert_eq!(s.key_at(text.find("\"a\"").unwrap()).unwrap(), "study.fmu");
        assert_eq!(
            s.key_at(text.find("0.2").unwrap()).unwrap(),
            "cases.grid.Crr"
        );
        assert_eq!(s.key_at(text.find("grid").unwrap()).unwrap(), "cases.grid");
    }

    #[test]
    fn toml_errors_name_file_line_and_key() {
        #[derive(serde::Deserialize, Debug)]
        #[allow(dead_code)]
        struct T {
            n: i64,
        }
        let s = src("\nn = \"x\"\n");
        let e = toml::from_str::<T>(&s.text).unwrap_err();
        let msg = s.toml_error(&e).to_string();
        assert!(
            msg.starts_with("s.toml:2:5: key `n`: invalid type"),
            "{msg}"
        );
    }
}
