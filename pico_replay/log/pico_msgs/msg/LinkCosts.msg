# Costs of the planner's waypoint links after a tick (pico_stack.frames.LinkCosts).
# Link k joins waypoints edge_from[k] < edge_to[k] and costs costs[k] (metres-equivalent;
# +inf marks a blocked link). path lists the waypoint ids of the current plan.
builtin_interfaces/Time stamp
int32[] edge_from
int32[] edge_to
float64[] costs
int32[] path
