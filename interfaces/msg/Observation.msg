# Everything the search controller reads at one control step, in one message (paper §3:
# odometry pose, perceived emission intensity, IR proximity, relative localisation).
# The simulator publishes it next to the per-sensor topics (odom, intensity, ps0..ps7,
# relative_localisation), so that a search node needs one message per step instead of
# eleven; the values are the same, unrounded.

# Time of the readings (sim time when use_sim_time) and the robot's body frame (e.g. epuck_7/base_link).
std_msgs/Header header
# Position from odometry in the odom frame (the arena), x, in metres.
float64 x_m
# Position from odometry in the odom frame, y, in metres.
float64 y_m
# Heading from odometry, in radians, counter-clockwise from the odom frame's x axis, in (-pi, pi].
float64 heading_rad
# Perceived emission intensity (same units as the intensity topic, §4.1: I = eta + sum P/d^2, capped at 255).
float64 intensity
# Raw IR proximity values of ps0..ps7 in e-puck units (about 4095 at contact down to 67 at 0.07 m; the controller's obstacle threshold is in these units).
float64[8] proximity
# Every other robot the relative-localisation board sees, in the sensor's order.
NeighbourReading[] neighbours
