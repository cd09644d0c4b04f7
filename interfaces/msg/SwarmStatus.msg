# Progress of the whole swarm, published by the simulator: group fitness (targets found) and
# where the adaptation stands (paper §4.1: 100 iterations of 2 evaluations of 120 s each;
# §5: targets found in non-static environments).

# Sim time of this status (the /clock time when it was published).
builtin_interfaces/Time stamp
# PSO iteration in progress, 0-based (§4.1).
uint64 iteration
# Evaluation within the iteration: 0 = re-evaluating personal bests, 1 = evaluating new positions (noise-resistant PSO, §4.1).
uint32 evaluation
# Targets found by the whole swarm since the start (a robot within r = 0.10 m of a target finds it, §4.1).
uint64 targets_found
# Targets found by the whole swarm during the current evaluation (group fitness of one 120-s evaluation).
uint64 targets_found_in_evaluation
# Simulated time since the start, in seconds.
float64 sim_time_s
# Simulated seconds per wall-clock second over the last reporting interval (> 1 = faster than real time).
float64 real_time_factor
