//! `visroad config`: the effective configuration, so a user can see what a
//! layered set of files (the embedded default, the system file, their own)
//! adds up to before the daemon acts on it.

use clap::Subcommand;

use super::Context;

#[derive(Debug, Subcommand)]
pub enum ConfigCommand {
    /// Print the effective configuration as TOML, after a comment naming
    /// the files laid over the embedded default (validated as a whole, as
    /// every command reads it).
    Show,
    /// Print the files laid over the embedded default, lowest first, one
    /// per line (nothing when only the embedded default is used).
    Files,
}

pub fn run(ctx: &Context, cmd: ConfigCommand) -> anyhow::Result<()> {
    match cmd {
        ConfigCommand::Show => {
            let layers: Vec<String> = std::iter::once(visroad::config::DEFAULT_NAME.to_string())
                .chain(ctx.config_files.iter().map(|p| p.display().to_string()))
                .collect();
            println!("# effective configuration: {}", layers.join(", then "));
            print!("{}", ctx.config_text);
        }
        ConfigCommand::Files => {
            for f in &ctx.config_files {
                println!("{}", f.display());
            }
        }
    }
    Ok(())
}
