//! Helpers shared by the integration tests (each test file uses its own part of them).
#![allow(dead_code)]

pub mod child;
