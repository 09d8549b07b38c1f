//! Placeholder: the FK + Jacobian + DLS benchmark against `k` is being written (issue 2).
fn main() {}
