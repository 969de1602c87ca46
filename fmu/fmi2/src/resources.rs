//! `fmuResourceLocation` → a folder: the URI forms importers actually pass
//! (`file:///p`, `file:/p`, `file://localhost/p`, with or without a trailing slash,
//! percent-encoded), FMI 2.0 §2.1.5.

use std::path::PathBuf;

/// Parses a resource location. `Ok(None)` for NULL or empty (no resources needed);
/// an error naming the problem for anything that is not a local `file:` URI.
pub fn parse_resource_location(uri: Option<&str>) -> Result<Option<PathBuf>, String> {
    let Some(uri) = uri.filter(|u| !u.is_empty()) else {
        return Ok(None);
    };
    let rest = strip_prefix_ignore_case(uri, "file:")
        .ok_or_else(|| format!("resource location `{uri}` is not a file: URI"))?;
    let path = if let Some(authority_and_path) = rest.strip_prefix("//") {
        // file://host/path: only an empty host or localhost is local.
        let slash = authority_and_path
            .find('/')
            .unwrap_or(authority_and_path.len());
        let host = &authority_and_path[..slash];
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return Err(format!(
                "resource location `{uri}` names the remote host `{host}`"
            ));
        }
        &authority_and_path[slash..]
    } else {
        rest
    };
    if !path.starts_with('/') {
        return Err(format!("resource location `{uri}` has no absolute path"));
    }
    let decoded = percent_decode(path).map_err(|e| format!("resource location `{uri}`: {e}"))?;
    let trimmed = decoded.trim_end_matches('/');
    Ok(Some(PathBuf::from(if trimmed.is_empty() {
        "/"
    } else {
        trimmed
    })))
}

fn strip_prefix_ignore_case<'a>(s: &'a str, prefix: &str) -> Option<&'a str> {
    let head = s.get(..prefix.len())?;
    head.eq_ignore_ascii_case(prefix)
        .then(|| &s[prefix.len()..])
}

/// Decodes `%XX` escapes (UTF-8 bytes).
fn percent_decode(s: &str) -> Result<String, String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = s
                .get(i + 1..i + 3)
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("bad percent escape at byte {i}"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| "percent escapes do not form UTF-8".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parsed(uri: &str) -> PathBuf {
        parse_resource_location(Some(uri)).unwrap().unwrap()
    }

    #[test]
    fn accepted_forms_give_the_same_folder() {
        let want = PathBuf::from("/tmp/my fmu/resources");
        for uri in [
            "file:///tmp/my%20fmu/resources",
            "file:///tmp/my%20fmu/resources/",
            "file:/tmp/my%20fmu/resources",
            "file://localhost/tmp/my%20fmu/resources/",
            "FILE:///tmp/my fmu/resources",
        ] {
            assert_eq!(parsed(uri), want, "{uri}");
        }
    }

    #[test]
    fn null_or_empty_means_none_and_others_are_errors() {
        assert_eq!(parse_resource_location(None).unwrap(), None);
        assert_eq!(parse_resource_location(Some("")).unwrap(), None);
        for uri in [
            "http://x/y",
            "file://server/share",
            "file:relative",
            "file:///a%2",
            "file:///a%ff",
        ] {
            assert!(parse_resource_location(Some(uri)).is_err(), "{uri}");
        }
    }
}
