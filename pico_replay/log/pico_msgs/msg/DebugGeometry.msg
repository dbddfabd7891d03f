# Optional geometry the stack exposes for plots (pico_stack.frames.DebugGeometry).
# Arrays are row-major flattenings; frames are in the names (robot frame: x forward, y left).
builtin_interfaces/Time stamp
# (N, 2, 2): x0 y0 x1 y1 per wall segment [m]
float64[] segments_in_robot
# (M, 2): x y per corner [m]
float64[] corners_in_robot
# (M,): 1.0 for a convex corner, 0.0 for a concave one
float64[] corner_convex
# (K, 2, 2): x0 y0 x1 y1 per gap [m]
float64[] gaps_in_robot
# (0,) or (2,): the current setpoint x y [m]
float64[] setpoint_in_robot
# (P, 3): x [m] y [m] a [rad] per particle, map frame
float64[] particles_in_map
