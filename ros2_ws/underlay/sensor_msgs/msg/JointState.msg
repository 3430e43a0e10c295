# The state of a set of torque controlled joints; all arrays are empty or of the same length.
std_msgs/Header header

string[] name
float64[] position
float64[] velocity
float64[] effort
