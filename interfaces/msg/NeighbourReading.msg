# One robot seen by a range-and-bearing (relative-localisation) board, with the emission
# intensity it last shared (paper §3: robots "continually share their current position and
# most recent perceived emission intensity").

# The robot seen: its index, as in the namespace epuck_<robot_id>.
uint32 robot_id
# Distance between the two robots' centres, in metres (only robots within RL_RANGE take part, §3).
float64 range_m
# Direction of the seen robot relative to the observer's heading, in radians, counter-clockwise positive, in (-pi, pi].
float64 bearing_rad
# The seen robot's most recent perceived emission intensity (same units as the intensity topic, §4.1: I = eta + sum P/d^2).
float64 intensity
# Where the seen robot reports it sensed the highest intensity since its evaluation began, in
# its odometry frame (in simulation the arena's), x, in metres (what a PSO-inspired search is
# attracted to; the chemotaxis ignores it).
float64 best_x_m
# The same place, y, in metres.
float64 best_y_m
# The intensity sensed there; -inf when nothing is reported. A driver that does not send it
# leaves 0 at the origin, which never beats an intensity a robot sensed (they are >= 0).
float64 best_intensity
