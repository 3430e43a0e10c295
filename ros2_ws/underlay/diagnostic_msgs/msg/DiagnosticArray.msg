# The status of several components of a robot.
std_msgs/Header header
DiagnosticStatus[] status
