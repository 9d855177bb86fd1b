# Progress of OIL (observe / rehearse / act), one message per phase.
std_msgs/Header header

# Observation round, from 1.
uint32 round
# "observe", "rehearse" or "act".
string phase
# Each teacher's name and value V(t) from this round's state s1.
string[] teacher_names
float64[] teacher_values
# Index of the selected teacher t* in teacher_values.
int32 selected_teacher
# The learner's value V(learner) and the advantage V(learner) - V(t*).
float64 learner_value
float64 advantage
# Environment steps used so far.
uint64 env_steps
