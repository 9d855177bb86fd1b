# An OIL rollout worker announcing itself, twice a second (/oil/rollout/workers).
# A supervisor sends rollouts to the workers it hears; one not heard from for
# a while has left, and its rollouts go to others.
std_msgs/Header header

# Unique in the graph: the node's name, host and process.
string worker
# "car" or "uav".
string vehicle
# A digest of the simulator's and the teachers' configuration: a supervisor
# uses only workers whose digest is its own.
uint64 config_digest
# The learner network it holds (0: none yet).
uint32 model_version
# Jobs waiting, and jobs done since it started.
uint32 queued
uint64 done
