# Initial ROS parameters of every search node (/epuck_<i>/epuck_search), paper §3: the
# centre of the PSO's ranges (§4.1). The PSO adapter replaces them at the start of every
# evaluation; `ros2 param set` changes them until its next assignment. Units: metres and
# radians. Kept equal to epuck_search::SearchParams::default() by
# launch_scripts/tests/launch_files.rs.
/**:
  ros__parameters:
    step_size_m: 0.55
    rl_range_m: 1.95
    cw_limit_rad: 1.5707963267948966
    ccw_limit_rad: 1.5707963267948966
