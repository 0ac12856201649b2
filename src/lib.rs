#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]
pub mod charts;
pub mod classify;
pub mod harness;
