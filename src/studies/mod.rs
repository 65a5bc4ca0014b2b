//! Study One and Study Two of the seed (Chapters 6–7) end to end. The tracking reference with
//! the joint moments they use is [`crate::reference_moments`] (re-exported here under its
//! earlier path).

pub use crate::reference_moments;
pub mod energy_transfer;
pub mod gate;
pub mod report;
pub mod scan;
pub mod seed;
pub mod starts;
pub mod study_one;
pub mod study_two;
