//! `fdt-build generate`: shell completions and man pages from the clap definitions.
//!
//! The command is hidden from `--help`; packagers run it at build time:
//! `fdt-build generate completions bash > fdt-build.bash`,
//! `fdt-build generate man --out-dir man/` (one page per command: `fdt-build.1`,
//! `fdt-build-batch.1`, …) or `fdt-build generate man > fdt-build.1`.

use clap::{Args, Subcommand};
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `fdt-build generate`.
#[derive(Args, Debug)]
pub struct GenerateArgs {
    #[command(subcommand)]
    what: What,
}

#[derive(Subcommand, Debug)]
enum What {
    /// Print a completion script for SHELL (bash, zsh, fish, elvish, powershell).
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Print the man page, or write one page per command into a folder.
    Man {
        /// Write fdt-build.1 and fdt-build-COMMAND.1 here instead of printing fdt-build.1.
        #[arg(long)]
        out_dir: Option<PathBuf>,
    },
}

/// Runs `fdt-build generate` for the command line `cmd`; returns the exit code.
pub fn run(a: &GenerateArgs, mut cmd: clap::Command) -> i32 {
    match &a.what {
        What::Completions { shell } => {
            // Into memory first: clap_complete panics when its writer fails (a closed pipe).
            let mut text = Vec::new();
            completions(*shell, &mut cmd, &mut text);
            crate::emit(&String::from_utf8_lossy(&text), 0)
        }
        What::Man { out_dir: None } => {
            let mut out = std::io::stdout().lock();
            match clap_mangen::Man::new(cmd)
                .render(&mut out)
                .and_then(|()| out.flush())
            {
                Ok(()) => 0,
                Err(e) => {
                    eprintln!("error: cannot write the man page: {e}");
                    2
                }
            }
        }
        What::Man { out_dir: Some(dir) } => match write_pages(cmd, dir) {
            Ok(()) => 0,
            Err(e) => {
                eprintln!("error: cannot write man pages to {}: {e}", dir.display());
                2
            }
        },
    }
}

/// Writes the completion script of `cmd` for `shell`.
fn completions(shell: clap_complete::Shell, cmd: &mut clap::Command, out: &mut dyn Write) {
    let name = cmd.get_name().to_string();
    clap_complete::generate(shell, cmd, name, out);
}

/// Writes `NAME.1` and `NAME-COMMAND.1` for each visible subcommand into `dir`.
fn write_pages(cmd: clap::Command, dir: &std::path::Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let name = cmd.get_name().to_string();
    let mut page = Vec::new();
    clap_mangen::Man::new(cmd.clone()).render(&mut page)?;
    fdt_build::write_atomic(&dir.join(format!("{name}.1")), &page)?;
    for sub in cmd.get_subcommands().filter(|s| !s.is_hide_set()) {
        let sub_name = format!("{name}-{}", sub.get_name());
        let mut page = Vec::new();
        clap_mangen::Man::new(
            sub.clone()
                .display_name(sub_name.clone())
                .bin_name(sub_name.clone()),
        )
        .render(&mut page)?;
        fdt_build::write_atomic(&dir.join(format!("{sub_name}.1")), &page)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_command_line_is_consistent() {
        crate::Cli::command().debug_assert();
    }

    #[test]
    fn completions_know_the_batch_options() {
        let mut out = Vec::new();
        completions(
            clap_complete::Shell::Bash,
            &mut crate::Cli::command(),
            &mut out,
        );
        let text = String::from_utf8(out).unwrap();
        assert!(text.contains("fdt-build"));
        assert!(text.contains("--message-format"));
        assert!(text.contains("--depfile"));
    }

    #[test]
    fn man_pages_per_command_and_none_for_hidden_ones() {
        let dir = tempfile::tempdir().unwrap();
        write_pages(crate::Cli::command(), dir.path()).unwrap();
        let main = std::fs::read_to_string(dir.path().join("fdt-build.1")).unwrap();
        assert!(main.contains(".TH fdt-build 1"), "{main}");
        let batch = std::fs::read_to_string(dir.path().join("fdt-build-batch.1")).unwrap();
        assert!(batch.contains(".TH fdt-build-batch 1"), "{batch}");
        assert!(batch.contains("\\fB\\-\\-fail\\-fast\\fR"), "{batch}");
        assert!(!dir.path().join("fdt-build-generate.1").exists());
    }
}
