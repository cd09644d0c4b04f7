# What one robot's range-and-bearing board reports at one instant (paper §3, relative
# localisation and communication "not restricted to line-of-sight").

# Time of the readings (sim time when use_sim_time) and the observer's body frame (e.g. epuck_7/base_link).
std_msgs/Header header
# Every other robot the board sees, in the sensor's order; the controller filters by RL_RANGE itself.
NeighbourReading[] neighbours
