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

# With label_with: the visited states and, per labelling teacher, its command
# for each, as MessagePack [[Observation, ...], [[Command, ...], ...]]
# (oil_core's types); empty otherwise.
uint8[] labels
