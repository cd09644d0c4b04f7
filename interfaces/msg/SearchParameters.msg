# The four free parameters of the bio-inspired search algorithm (paper §3), in physical
# units after the PSO's linear scaling (§4.1). Mirrors epuck_search::SearchParams.

# STEP_SIZE: distance driven forward between two intensity measurements, in metres (PSO range [0.1, 1.0], §4.1).
float64 step_size_m
# RL_RANGE: robots at a distance <= this are perceived when choosing a bearing, in metres (PSO range [0.0, 3.9], §4.1).
float64 rl_range_m
# CW_LIMIT: maximum clockwise offset from 180 degrees of a random bearing, in radians (PSO range [0, pi], §4.1).
float64 cw_limit_rad
# CCW_LIMIT: maximum counter-clockwise offset from 180 degrees of a random bearing, in radians (PSO range [0, pi], §4.1).
float64 ccw_limit_rad
