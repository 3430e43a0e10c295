"""The graph's topic and service names (docs/design.md section 2): one place for every node."""

CAMERA_IMAGE = '/camera/image_raw'     # sensor_msgs/Image rgb8, sensor-data QoS
JOINT_STATES = '/joint_states'         # sensor_msgs/JointState
JOINT_COMMAND = '/rlp/joint_command'   # sensor_msgs/JointState: names + positions
LASER = '/rlp/laser'                   # std_msgs/Bool
EPISODE = '/rlp/episode'               # std_msgs/Header, EPISODE_QOS
START = '/rlp/start'                   # std_srvs/Trigger: starts an episode
PRR_IMAGE = '/prr/image'               # sensor_msgs/Image rgb8: I_reduce
PRR_LASER_PIXEL = '/prr/laser_pixel'   # geometry_msgs/PointStamped
PRR_REWARD = '/prr/reward'             # std_msgs/Float32
PRR_REMAINING = '/prr/remaining'       # std_msgs/Float32
POLICY_TARGET = '/policy/target'       # geometry_msgs/PointStamped in rlp_base
POLICY_START = '/policy/start'         # std_srvs/Trigger: policy_node alone
DIAGNOSTICS = '/diagnostics'           # diagnostic_msgs/DiagnosticArray

CAMERA_FRAME = 'camera'                # frame_id of camera images
BASE_FRAME = 'rlp_base'                # frame_id of points in the robot frame
