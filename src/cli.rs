//! The command lines of the tools in `src/bin` (clap): one rule for what a parse error or
//! `--help` does, so every tool answers the same way.

use clap::Parser;

/// Parses the process arguments: `Ok` the command line; `Err(None)` after `--help` /
/// `--version` (printed; exit 0); `Err(Some(message))` a usage error without clap's `error: `
/// prefix, for the tool to print with its name and the usage (exit 2).
pub fn parse<T: Parser>() -> Result<T, Option<String>> {
    match T::try_parse() {
        Ok(cli) => Ok(cli),
        Err(e) if matches!(e.kind(), clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion) => {
            let _ = e.print();
            Err(None)
        }
        Err(e) => Err(Some(e.render().to_string().trim_end().trim_start_matches("error: ").to_string())),
    }
}
