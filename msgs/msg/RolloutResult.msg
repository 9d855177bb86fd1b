# A rollout worker's answer to one oil_msgs/RolloutRequest (/oil/rollout/results).
std_msgs/Header header

string worker
uint64 job_id
# False when the job could not be carried out (message says why); the
# supervisor then sends it to another worker.
bool ok
string message

# What the trajectory accumulated (OIL's return is computed from these).
uint32 steps
float64 progress_m
float64 error_sum_m
float64 forward_speed_sum
bool terminal

# With label_with: every visited state as 26 floats (oil_core's
# Observation::to_array: the five waypoints' x, y, z in the heading frame,
# speed, velocity (3), roll, pitch, yaw, angular rate (3), altitude) and, per
# labelling teacher in the request's order, its command for each state (car:
# throttle, steering; uav: throttle, aileron, elevator, rudder); both empty
# otherwise.
float32[] states
float32[] labels
