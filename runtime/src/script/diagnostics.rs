//! Turning rhai errors into one-line messages a user can act on: `file:line:col: what`, with
//! the call chain when the error happened inside a script function, and close matches for
//! misspelt names.

use rhai::{EvalAltResult, ParseError, ParseErrorType, Position};

/// `file:line:col` of a position (just `file` when rhai knows no position).
pub fn locate(file: &str, pos: Position) -> String {
    match (pos.line(), pos.position()) {
        (Some(l), Some(c)) => format!("{file}:{l}:{c}"),
        (Some(l), None) => format!("{file}:{l}"),
        _ => file.to_owned(),
    }
}

/// A compile error as `file:line:col: message`.
pub fn parse_error(file: &str, err: &ParseError) -> String {
    let msg = match err.err_type() {
        ParseErrorType::VariableUndefined(name) => format!("unknown variable '{name}'"),
        ParseErrorType::ModuleUndefined(name) => {
            format!("unknown module '{name}' (mission scripts cannot import modules)")
        }
        other => other.to_string(),
    };
    format!("{}: {msg}", locate(file, err.position()))
}

/// Where `fn name` is defined in `source` (1-based line and column of `fn`).
pub fn fn_definition(source: &str, name: &str) -> Position {
    let pattern = format!("fn {name}");
    source
        .lines()
        .enumerate()
        .find_map(|(i, line)| {
            let col = line.find(&pattern)?;
            let rest = line[col + pattern.len()..].trim_start();
            rest.starts_with('(')
                .then(|| Position::new((i + 1) as u16, (col + 1) as u16))
        })
        .unwrap_or(Position::NONE)
}

/// A runtime error as `file:line:col: message (in fn a > b)`; `phase` names the callback
/// (`on_step at t = 5 s`) so the user knows when it happened. rhai gives no position for
/// some limit errors (operations, wall time, call depth); they point at `fallback`, the
/// definition of the callback that did not return.
pub fn eval_error(file: &str, phase: &str, err: &EvalAltResult, fallback: Position) -> String {
    let mut chain: Vec<&str> = Vec::new();
    let mut pos = err.position();
    let mut inner = err;
    while let EvalAltResult::ErrorInFunctionCall(name, _, next, call_site) = inner {
        // Endless recursion nests the same call dozens of times: show it once.
        if chain.last() != Some(&name.as_str()) {
            chain.push(name.as_str());
        }
        if !call_site.is_none() {
            pos = *call_site;
        }
        inner = next;
    }
    if !inner.position().is_none() {
        pos = inner.position();
    }
    let mut msg = describe(inner);
    if pos.is_none() {
        pos = fallback;
        msg.push_str(" (this callback did not return)");
    }
    if !chain.is_empty() {
        msg.push_str(&format!(" (in fn {})", chain.join(" > ")));
    }
    format!("{}: {msg} [{phase}]", locate(file, pos))
}

/// The message of one error without rhai's own position suffix.
fn describe(err: &EvalAltResult) -> String {
    match err {
        EvalAltResult::ErrorRuntime(d, _) => d.to_string(),
        EvalAltResult::ErrorVariableNotFound(name, _) => format!("unknown variable '{name}'"),
        EvalAltResult::ErrorFunctionNotFound(sig, _) => format!("unknown function {sig}"),
        EvalAltResult::ErrorTooManyOperations(_) => {
            "operation limit of one callback exceeded (endless loop?)".to_owned()
        }
        EvalAltResult::ErrorTerminated(why, _) => why.to_string(),
        EvalAltResult::ErrorStackOverflow(_) => {
            "call depth limit exceeded (endless recursion?)".to_owned()
        }
        other => {
            let text = other.to_string();
            let suffix = format!(" ({})", other.position());
            text.strip_suffix(&suffix).unwrap_or(&text).to_owned()
        }
    }
}

/// Up to `max` of `candidates` closest to `name` (Jaro-Winkler, case-insensitive), best first.
pub fn close_matches<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
    max: usize,
) -> Vec<&'a str> {
    let key = name.to_lowercase();
    let mut scored: Vec<(f64, &str)> = candidates
        .into_iter()
        .map(|c| (strsim::jaro_winkler(&key, &c.to_lowercase()), c))
        .filter(|(s, _)| *s >= 0.7)
        .collect();
    scored.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(b.1)));
    scored.into_iter().take(max).map(|(_, c)| c).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn close_matches_rank_the_typo_first_and_drop_unrelated_names() {
        let names = ["theta", "omega", "beta", "leg[1].cmd", "x", "F_N"];
        let m = close_matches("thetta", names, 3);
        assert_eq!(m.first(), Some(&"theta"));
        assert!(!m.contains(&"F_N"));
        assert_eq!(close_matches("leg[1].cdm", names, 1), vec!["leg[1].cmd"]);
        assert!(close_matches("zzzzzz", names, 3).is_empty());
    }
}
