//! Placeholder until its issue lands: exits non-zero so nothing mistakes it for the real node.
fn main() {
    eprintln!("path_planning_input: not built yet in this checkout");
    std::process::exit(2);
}
