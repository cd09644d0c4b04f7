# One robot's PSO particle state, broadcast on the neighbourhood topic after each iteration's
# two evaluations (paper §4.1: robots "communicate the resulting fitness measure").
# Mirrors pso_adapter::ParticleState plus who sent it and when.

# Sender: the robot (and particle) index, 0-based, as in the namespace epuck_<robot_id>.
uint32 robot_id
# PSO iteration this state is the result of, 0-based (§4.1: 100 iterations of 2 evaluations).
uint64 iteration
# Personal best position in the PSO's normalised space, unbounded (not clamped to [0, 1]; §4.1), in the order STEP_SIZE, RL_RANGE, CW_LIMIT, CCW_LIMIT (§3).
float64[] personal_best
# Running mean of all evaluations of personal_best (fitness normalised to 1.0 = intensity 255; §4.1); meaningful only if personal_best_evaluations > 0.
float64 personal_best_fitness
# Number of evaluations averaged into personal_best_fitness (noise-resistant PSO, §4.1); 0 = not evaluated yet.
uint32 personal_best_evaluations
# What this iteration measured, for monitoring (the PSO update uses only the fields above).
# Individual fitness of this iteration's re-evaluation of the personal best (before it was averaged in).
float64 personal_best_evaluation_fitness
# Individual fitness of this iteration's new position.
float64 position_fitness
# The new position as run in this iteration (normalised, clamped to [0, 1]; same order as personal_best).
float64[] evaluated_position
# Intensity samples the fitness meter rejected as non-finite in this iteration's two evaluations.
uint64 rejected_samples
