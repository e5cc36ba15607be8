//! Finds the line of a key in TOML text, so validation errors can point at
//! it. Understands the plain layout configs are written in: `[table]` and
//! `[[array]]` headers followed by `key = value` lines.

/// 1-based line of `path` (e.g. `arm.joints[1].limits_deg`, `sim.fps`), if found.
pub fn line_of(text: &str, path: &str) -> Option<usize> {
    let (table, index, key) = split(path);
    let mut occurrence = 0usize;
    let mut inside = table.is_empty();
    let mut array_header_seen = false;
    for (n, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if let Some(header) = line.strip_prefix("[[").and_then(|l| l.split("]]").next()) {
            inside = false;
            if header.trim() == table {
                if array_header_seen {
                    occurrence += 1;
                }
                array_header_seen = true;
                inside = Some(occurrence) == index;
                if key.is_empty() && inside {
                    return Some(n + 1);
                }
            }
        } else if let Some(header) = line.strip_prefix('[').and_then(|l| l.split(']').next()) {
            inside = header.trim() == table && index.is_none();
            if key.is_empty() && inside {
                return Some(n + 1);
            }
        } else if inside && !key.is_empty() {
            let name = line.split('=').next().unwrap_or("").trim();
            if line.contains('=') && name == key {
                return Some(n + 1);
            }
        }
    }
    None
}

/// `a.b[2].c` → (`a.b`, Some(2), `c`); `a.b` → (`a`, None, `b`); `a.b[2]` → (`a.b`, Some(2), ``).
fn split(path: &str) -> (String, Option<usize>, String) {
    if let Some(open) = path.rfind('[') {
        let close = path[open..]
            .find(']')
            .map(|c| open + c)
            .unwrap_or(path.len());
        let index = path[open + 1..close].parse().ok();
        let rest = path.get(close + 1..).unwrap_or("").trim_start_matches('.');
        return (path[..open].to_string(), index, rest.to_string());
    }
    match path.rfind('.') {
        Some(dot) => (path[..dot].to_string(), None, path[dot + 1..].to_string()),
        None => (String::new(), None, path.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::line_of;

    const TEXT: &str = "top = 1\n[sim]\nfps = 30\n[[arm.joints]]\nname = \"a\"\nlimits_deg = [0, 1]\n[[arm.joints]]\nname = \"b\"\nlimits_deg = [2, 1]\n";

    #[test]
    fn finds_keys_in_tables_and_arrays() {
        assert_eq!(line_of(TEXT, "top"), Some(1));
        assert_eq!(line_of(TEXT, "sim.fps"), Some(3));
        assert_eq!(line_of(TEXT, "arm.joints[0].limits_deg"), Some(6));
        assert_eq!(line_of(TEXT, "arm.joints[1].limits_deg"), Some(9));
        assert_eq!(line_of(TEXT, "arm.joints[1]"), Some(7));
        assert_eq!(line_of(TEXT, "sim.missing"), None);
    }
}
