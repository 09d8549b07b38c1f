//! `--help` / `-h` on a node: what it is and its parameters, then exit 0, without a master.
//! The parameter list is not kept anywhere: it is what the node's own reading code reads, run
//! in describing mode ([`params::describing`]), so it cannot drift from what the node reads.

use super::params::{self, ParamDoc};

/// True when the command line asks for help (`--help` or `-h`; ROS's `__name:=...` and
/// `name:=value` arguments are not looked at).
pub fn requested() -> bool {
    std::env::args().skip(1).any(|a| a == "--help" || a == "-h")
}

/// The help text of node `name`: `about`, then each parameter with its type, default and meaning.
pub fn text(name: &str, about: &str, docs: &[ParamDoc]) -> String {
    let mut out = format!(
        "{name}: {about}\n\nusage: rosrun motomini_dik {name} [_param:=value ...]   (or from a launch file)\n\nparameters (~: the node's private namespace):\n"
    );
    for d in docs {
        let default =
            if d.default.starts_with("required") { d.default.clone() } else { format!("default {}", d.default) };
        out.push_str(&format!("  {}  ({}, {default})\n      {}\n", d.name, d.kind, d.meaning));
    }
    out
}

/// With `--help`/`-h` on the command line: prints the help of node `name` (its parameters are
/// what `read` reads) and exits 0; else returns and the node starts. `read` failing on the
/// defaults is a bug of the node: named, exit 1.
pub fn print_and_exit_if_requested(name: &str, about: &str, read: impl FnOnce() -> Result<(), String>) {
    if !requested() {
        return;
    }
    let (docs, result) = params::describing(read);
    if let Err(e) = result {
        eprintln!("{name} --help: reading the parameters' defaults failed: {e}");
        std::process::exit(1);
    }
    print!("{}", text(name, about, &docs));
    std::process::exit(0);
}
