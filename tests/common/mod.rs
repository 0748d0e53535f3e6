//! Helpers shared by the integration tests: the Clarabel QP oracle of
//! Problem 1 (seed paper, section III-B) and its random test cases.
pub mod fixture;
pub mod procs;
pub mod qp;
