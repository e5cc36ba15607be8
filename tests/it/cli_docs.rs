//! `docs/cli.md` against the binary: every command's `--help` is there as
//! the binary prints it, and every command the binary has is there.
//! `make docs` (scripts/cli-docs.sh) regenerates the file after a change to
//! the CLI; both take the help at 100 columns.

use std::collections::BTreeSet;
use std::process::Command;

/// `(path, help text)` for each `## visroad <path>` heading and the
/// ```` ```text ```` block under it.
fn documented() -> Vec<(String, String)> {
    let md = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/cli.md"))
        .expect("docs/cli.md exists");
    let mut out = Vec::new();
    let mut lines = md.lines();
    while let Some(line) = lines.next() {
        let Some(path) = line.strip_prefix("## visroad") else {
            continue;
        };
        let path = path.trim().to_string();
        assert_eq!(
            lines.next().map(str::trim),
            Some(""),
            "a blank line after '{line}'"
        );
        assert_eq!(lines.next(), Some("```text"), "a text block under '{line}'");
        let block: Vec<&str> = lines.by_ref().take_while(|l| *l != "```").collect();
        out.push((path, block.join("\n")));
    }
    out
}

fn help(path: &str) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_visroad"))
        .args(path.split_whitespace())
        .arg("--help")
        .env("COLUMNS", "100")
        .output()
        .unwrap();
    assert!(o.status.success(), "visroad {path} --help failed");
    String::from_utf8(o.stdout).unwrap().trim_end().to_string()
}

/// The subcommands a help text lists under `Commands:` (less `help`).
fn subcommands(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| *l != "Commands:")
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter(|l| !l.starts_with("   "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(String::from)
        .collect()
}

#[test]
fn every_synopsis_in_docs_cli_md_is_what_the_binary_prints() {
    let docs = documented();
    assert!(docs.len() > 20, "only {} commands documented", docs.len());
    for (path, text) in &docs {
        assert_eq!(
            text.trim_end(),
            help(path),
            "docs/cli.md disagrees with `visroad {path} --help`: run scripts/cli-docs.sh"
        );
    }
}

#[test]
fn every_command_of_the_binary_is_in_docs_cli_md() {
    let mut binary = BTreeSet::new();
    let mut todo = vec![String::new()];
    while let Some(path) = todo.pop() {
        for sub in subcommands(&help(&path)) {
            todo.push(format!("{path} {sub}").trim().to_string());
        }
        binary.insert(path);
    }
    let documented: BTreeSet<String> = documented().into_iter().map(|(p, _)| p).collect();
    let missing: Vec<_> = binary.difference(&documented).collect();
    let extra: Vec<_> = documented.difference(&binary).collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "not in docs/cli.md: {missing:?}; not in the binary: {extra:?} (run scripts/cli-docs.sh)"
    );
}
