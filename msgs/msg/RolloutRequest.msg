# One rollout for an OIL rollout worker (/oil/rollout/requests), sent by the
# supervisor with rollouts:=workers. Every worker receives every request and
# carries out those addressed to it. A request sent again (its worker did not
# answer in time, or left) keeps its job_id, and only the first result counts.
std_msgs/Header header

# The worker it is for: the name it announces on /oil/rollout/workers.
string worker
uint64 job_id

# The committed track s1 is on, and s1 itself: the simulator's complete
# dynamic state (oil_sim's SimState) as MessagePack.
string track
uint8[] snapshot

# Who drives: a teacher number (1-5), or 0 for the learner network of
# model_version (as published on /control_model).
uint8 teacher
uint32 model_version
# At most this many steps (fewer when a terminal state ends the rollout).
uint32 steps
# Teacher numbers whose commands label every visited state (each restarted at
# s1 and fed the states in order); empty: no labels.
uint8[] label_with
