# A trained control network, published by the OIL supervisor and hot-swapped
# by the control node.
std_msgs/Header header

# Serialisation of data: "onnx" (an ONNX ModelProto).
string format
# Increases with every model a supervisor publishes.
uint32 version
# "car" or "uav".
string vehicle
# Layout version of the network's input features.
uint32 feature_version
uint8[] data
