//! `mirrorball completions SHELL` and `mirrorball man`: what a shell and `man` need, made from
//! the same definitions the parser uses, so they never fall behind the options.

use anyhow::Result;
use std::io::Write;
use std::path::Path;

/// Arguments of `mirrorball completions`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
Examples:
  mirrorball completions bash > ~/.local/share/bash-completion/completions/mirrorball
  mirrorball completions zsh > ~/.zfunc/_mirrorball
  mirrorball completions fish > ~/.config/fish/completions/mirrorball.fish")]
pub struct CompletionsArgs {
    /// The shell.
    pub shell: clap_complete::Shell,
}

/// Arguments of `mirrorball man`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
Examples:
  mirrorball man | man -l -
  mirrorball man -o man && man -l man/mirrorball-render.1")]
pub struct ManArgs {
    /// Write mirrorball.1 and a page for each command (mirrorball-render.1, ...) into this
    /// folder, all or none, instead of printing mirrorball.1.
    #[arg(short, long)]
    pub output: Option<String>,
}

/// Prints the completion script of `a.shell` for `cmd`.
pub fn completions(a: CompletionsArgs, mut cmd: clap::Command) -> Result<()> {
    let mut out = Vec::new();
    clap_complete::generate(a.shell, &mut cmd, "mirrorball", &mut out);
    write_stdout(&out)
}

/// The roff of the page of `cmd`, titled `title`.
fn page(cmd: clap::Command, title: &str) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    clap_mangen::Man::new(cmd).title(title).render(&mut out)?;
    Ok(out)
}

/// Prints mirrorball(1), or writes every page into `a.output`.
pub fn man(a: ManArgs, cmd: clap::Command, quiet: bool) -> Result<()> {
    let Some(dir) = a.output else {
        return write_stdout(&page(cmd, "mirrorball")?);
    };
    let mut set = mirrorball_io::OutputSet::new();
    let dir = Path::new(&dir);
    set.bytes(&page(cmd.clone(), "mirrorball")?, &dir.join("mirrorball.1"))?;
    for sub in cmd.get_subcommands().filter(|s| s.get_name() != "help") {
        let name = format!("mirrorball-{}", sub.get_name());
        set.bytes(&page(sub.clone(), &name)?, &dir.join(format!("{name}.1")))?;
    }
    let written = set.commit()?;
    if !quiet {
        eprintln!(
            "wrote {} manual pages into {}",
            written.len(),
            dir.display()
        );
    }
    Ok(())
}

/// Writes `bytes` to standard output (a closed pipe ends the command quietly).
fn write_stdout(bytes: &[u8]) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(bytes)?;
    out.flush()?;
    Ok(())
}
