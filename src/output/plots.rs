//! PNG plots of a trace (to be written).
