# The control node's answer to every oil_msgs/ControlModel it receives
# (latched on /control/model_status): which network drives now.
std_msgs/Header header

# The version of the model this message is about.
uint32 version
# True when it was swapped in and now drives; false when it was refused
# (message says why) and the model before it still drives.
bool active
string message
