# The robots the simulator no longer waits for in lockstep: no command for
# give_up_after_steps steps in a row (a controller that died, hangs, or holds its answer
# for too long). Published by the simulator whenever the set changes (reliable, transient
# local: a node that starts late gets the current set). A robot leaves the set with its
# next command. PSO adapters do not wait for these neighbours' particle states (not in the
# paper, whose robots never fail).

# Sim time of the change.
builtin_interfaces/Time stamp
# Simulator step of the change.
uint64 step
# Robot indices (i of /epuck_<i>), ascending.
uint32[] robots
