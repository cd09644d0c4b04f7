//! `swarm replay`: a bag published back onto DDS.
