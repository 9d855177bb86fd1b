# The track a simulator runs (latched on /track), so that a bag of the run
# says what it was driven on and `oil bag eval` can score it.
std_msgs/Header header

# The track's name (a committed track, or the name inside a track file).
string name
# "car" or "uav".
string vehicle
# Length of one lap along the centre line (car) or racing line (UAV), metres.
float64 lap_length_m
# Road width (car) or 0 (UAV), metres.
float64 width_m
# Number of gates (UAV) or 0 (car).
uint32 gates
