//! Studies of the model beyond one reproduction (issue #9): [`landscape`], the fitness of
//! fixed homogeneous parameters over a grid of the four parameters.

pub mod landscape;
