#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]
pub mod charts;
pub use jointdf_harness as harness;
pub use jointdf_harness::classify;
