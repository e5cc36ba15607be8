//! Vision front end speed, stage by stage (placeholder replaced below).
fn main() {}
