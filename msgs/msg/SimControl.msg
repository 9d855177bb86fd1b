# A request to the simulator node (topic /sim/control): what OIL needs to
# roll several drivers out from one state. The simulator answers each request
# once on /sim/control_result (a repeated request_id gets the same answer
# again, without doing it twice), then publishes the frame that follows.
std_msgs/Header header

# Increases with every request of one client; the answer carries it back.
uint32 request_id
# "snapshot": keep the current state under snapshot_id (replacing one kept before).
# "restore": continue from the state kept under snapshot_id.
# "reset": start a fresh lap on the committed track named track (empty: the
#          current one), at progress_m metres along it.
# "forget": drop the state kept under snapshot_id.
string op
uint32 snapshot_id
string track
float64 progress_m
