# One control-loop iteration of the PICO stack (pico_stack.frames.Tick): the schedule replay follows.
#
# Every message the tick consumed or produced is logged with log_time = stamp and sequence = index,
# so a tick is the group of messages with one sequence number. has_laser / has_odom say whether
# emc::IO::readLaserData / readOdometryData returned true this tick; the consumed /pico/laser and
# /pico/odom messages carry laser_stamp / odom_stamp in their headers.
#
# The float64 values below are what the stack saw. The standard messages store them only
# approximately (sensor_msgs/LaserScan limits are float32, a yaw becomes a quaternion), and replay
# must feed the stack bit-identical inputs.
uint64 index
builtin_interfaces/Time stamp

bool has_laser
builtin_interfaces/Time laser_stamp
float64 laser_angle_min
float64 laser_angle_increment
float64 laser_range_min
float64 laser_range_max

bool has_odom
builtin_interfaces/Time odom_stamp
float64 odom_x
float64 odom_y
float64 odom_yaw

# Yaw [rad] of /stack/pose and of /sim/ground_truth of this tick (0 when that message is absent).
float64 pose_yaw
float64 ground_truth_yaw
