# Something that happened in the simulation (topic /sim/events): the vehicle
# crashed or left the road and was put back ("terminal", with the reason), it
# completed a lap ("lap"), a reset or restore started a new episode ("reset"),
# or the simulation was paused or resumed ("paused", "resumed").
# header.stamp is the frame it happened at, header.frame_id "map".
std_msgs/Header header

string kind
# For "terminal": Collision, OffRoad, MissedGate, ...; for "reset": what asked.
string reason
# Arc length travelled since the lap's start, metres, and where the vehicle is.
float64 progress_m
geometry_msgs/Point position
