//! `visroad generate`: the man pages and shell completions, made from the
//! same clap definitions as `--help`, so they cannot disagree with the
//! binary. `make` writes them under `target/`, `make install` installs them.

use std::path::PathBuf;

use anyhow::Context as _;
use clap::{CommandFactory, Subcommand};
use clap_complete::Shell;

use crate::cli::Cli;

#[derive(Debug, Subcommand)]
pub enum GenerateCommand {
    /// Man pages: visroad.1 and one per subcommand (visroad-train.1, ...).
    Man {
        /// Folder to write them into (created if missing).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Completion scripts for bash, zsh and fish.
    Completions {
        /// Folder to write them into (created if missing).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
}

pub fn run(cmd: GenerateCommand) -> anyhow::Result<()> {
    let (out, what) = match &cmd {
        GenerateCommand::Man { out } => (out, "man pages"),
        GenerateCommand::Completions { out } => (out, "completions"),
    };
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    match &cmd {
        GenerateCommand::Man { .. } => clap_mangen::generate_to(Cli::command(), out),
        GenerateCommand::Completions { .. } => [Shell::Bash, Shell::Zsh, Shell::Fish]
            .into_iter()
            .try_for_each(|shell| {
                clap_complete::generate_to(shell, &mut Cli::command(), "visroad", out).map(drop)
            }),
    }
    .with_context(|| format!("writing the {what} into {}", out.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn man_pages_and_completions_cover_every_subcommand() {
        let dir = tempfile::tempdir().unwrap();
        let man = dir.path().join("man");
        run(GenerateCommand::Man { out: man.clone() }).unwrap();
        for page in ["visroad.1", "visroad-train.1", "visroad-bench-vision.1"] {
            let text = std::fs::read_to_string(man.join(page)).unwrap();
            assert!(text.contains(".TH"), "{page} is no man page");
        }
        let comp = dir.path().join("comp");
        run(GenerateCommand::Completions { out: comp.clone() }).unwrap();
        let bash = std::fs::read_to_string(comp.join("visroad.bash")).unwrap();
        assert!(bash.contains("silhouettes") && bash.contains("--dataset"));
        assert!(comp.join("_visroad").exists() && comp.join("visroad.fish").exists());
    }
}
