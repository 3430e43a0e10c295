# ROS time: seconds and nanoseconds since the epoch (or since start, for sim time).
int32 sec
uint32 nanosec
