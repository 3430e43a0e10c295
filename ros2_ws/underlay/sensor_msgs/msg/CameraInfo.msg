# Meta information for a camera.
std_msgs/Header header

uint32 height
uint32 width

string distortion_model   # e.g. plumb_bob
float64[] d               # distortion parameters
float64[9]  k             # 3x3 row-major intrinsic matrix
float64[9]  r             # 3x3 row-major rectification matrix
float64[12] p             # 3x4 row-major projection matrix

uint32 binning_x
uint32 binning_y
RegionOfInterest roi
