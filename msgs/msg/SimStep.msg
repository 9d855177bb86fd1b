# What one simulator step did (/sim/step): the quantities the paper's
# rewards and scoring are made of, so that a supervisor can score a
# trajectory driven over the graph. header.stamp is the stamp of the frame
# whose command the step applied.
std_msgs/Header header

# Arc length gained along the lane centre / racing line, metres (negative backwards).
float32 progress_m
# Distance to the lane centre / racing line after the step, metres.
float32 error_m
# Speed along the track direction after the step, m/s.
float32 forward_speed
# The vehicle reached a terminal state (off the road, crashed, lost); the
# simulator has put it back on the track.
bool terminal
# Why, when terminal; else empty.
string reason
# The command was unusable (non-finite, wrong vehicle) and the safe one ran.
bool rejected
