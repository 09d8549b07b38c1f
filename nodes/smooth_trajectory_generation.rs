//! Placeholder until its issue lands: exits non-zero so nothing mistakes it for the real node.
fn main() {
    eprintln!("smooth_trajectory_generation: not built yet in this checkout");
    std::process::exit(2);
}
