# Command for the car, as a driver's pedals and wheel.
std_msgs/Header header

# In [-1, 1]: positive is gas (fraction of full engine force), negative is
# brake (fraction of full brake force). The car does not reverse.
float32 throttle
# In [-1, 1]: fraction of the maximum steering angle; positive steers left.
float32 steering
