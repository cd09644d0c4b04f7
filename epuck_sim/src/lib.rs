//! epuck_sim
