# The simulator's answer to one oil_msgs/SimControl request (/sim/control_result).
# header.stamp is the stamp of the next frame the simulator publishes: after
# a restore or reset, the clock skips ahead by the simulator's episode_gap_s,
# so that stamps never repeat and controllers see the new episode (they
# restart their PID state on the gap).
std_msgs/Header header

uint32 request_id
string op
uint32 snapshot_id
# False when the request could not be carried out (message says why).
bool ok
string message
# The track now driven, and where along it the vehicle is: arc length
# travelled since the lap's start, and one lap's length, metres.
string track
float64 progress_m
float64 lap_length_m
