//! Test support for the workspace's crates (a dev-dependency only).
//!
//! [`alloc`]: a global allocator that counts allocations per thread, for the tests that check a
//! hot path does not allocate.

pub mod alloc;
