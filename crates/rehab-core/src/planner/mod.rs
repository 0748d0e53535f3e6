//! Problem 1 of the seed paper (section III-B).
