# What one robot's search controller is doing at one control step, for watching and
# recording a run (no node reads it to decide anything): its phase in the §3 behaviour
# (step forward, turn to a new bearing, reactive obstacle avoidance) and whether its bearing
# was chosen towards a neighbour that perceived more (§3's collaboration). Published by the
# search node while something reads it.

uint8 FORWARD=0
uint8 TURNING=1
uint8 AVOIDING=2

# Time of the observation the controller answered (sim time when use_sim_time) and the robot's body frame (e.g. epuck_7/base_link).
std_msgs/Header header
# FORWARD: driving a step of STEP_SIZE; TURNING: turning in place to a new bearing; AVOIDING: turning away from an obstacle (§3).
uint8 phase
# True if the bearing of the current step was chosen towards a neighbour with a higher shared intensity (§3), until the step ends.
bool following
# The neighbour followed (its index, as in the namespace epuck_<robot_id>); 0 when following is false.
uint32 followed_robot_id
