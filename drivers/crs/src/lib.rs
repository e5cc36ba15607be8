//! Everything that speaks to the CRS arm controller over RS-232.
