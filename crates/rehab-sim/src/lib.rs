//! Plants the `rehab` controller runs against, so that a hardware executive
//! never links a simulator: the reduced LIP plant (`lip`).
pub mod lip;
