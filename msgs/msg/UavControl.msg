# Command for the UAV in angle mode (self-levelling), as a pilot's sticks.
std_msgs/Header header

# In [0, 1]: collective thrust as a fraction of the maximum thrust.
float32 throttle
# In [-1, 1]: roll set-point as a fraction of the maximum tilt; positive banks right.
float32 aileron
# In [-1, 1]: pitch set-point as a fraction of the maximum tilt; positive pitches
# the nose down, which flies forward.
float32 elevator
# In [-1, 1]: yaw-rate set-point as a fraction of the maximum yaw rate; positive yaws left.
float32 rudder
