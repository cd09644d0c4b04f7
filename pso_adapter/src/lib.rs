//! pso_adapter
