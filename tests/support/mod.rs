//! Test-only code shared by the integration tests that need it (`mod support;`) and by
//! `benches/collocation.rs` (through `#[path]`): small optimal control problems with known
//! answers, a column-coloured finite-difference Jacobian to compare the hand-derived one
//! against (neither is part of the library: the solve path never uses finite differences),
//! running the binary (`cli`), reading a report's Markdown tables (`markdown`) and a scratch
//! directory removed when the test passes (`scratch`).

// Each test binary uses only part of this.
#![allow(dead_code)]

pub mod cli;
pub mod fd_jacobian;
pub mod markdown;
pub mod scratch;
pub mod test_problems;
