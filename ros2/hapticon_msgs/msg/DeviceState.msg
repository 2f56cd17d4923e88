# Hapticon's device state, one message per control cycle (or per --stream-rate period), on
# rt/hapticon/state: the fields of the state packet (docs/streams.md in the Hapticon repository)
# that the standard topics beside it (pose, twist, accel, joint_states) do not carry. The same
# sample gives all five topics the same header.stamp.
#
# SI units, base frame. header.frame_id is "hapticon_base"; header.stamp is the encoder sample's
# time on the system clock (ROS time).

# state values (core::DeviceState)
uint8 STATE_DISCONNECTED=0
uint8 STATE_CONNECTING=1
uint8 STATE_CONFIGURED=2
uint8 STATE_ENABLED=3
uint8 STATE_FAULT=4

# fault values (core::FaultCode; 0: none)
uint8 FAULT_NONE=0
uint8 FAULT_ESTOP=1
uint8 FAULT_JOINT_LIMIT=2
uint8 FAULT_VELOCITY=3
uint8 FAULT_TORQUE=4
uint8 FAULT_NON_FINITE=5
uint8 FAULT_JUMP=6
uint8 FAULT_MISSING_SAMPLE=7
uint8 FAULT_STALE_SAMPLE=8
uint8 FAULT_DEVICE_ERROR=9

# flags bits
uint16 FLAG_ESTIMATE_VALID=1
uint16 FLAG_HANDLE_VALID=2
uint16 FLAG_MEASUREMENT_USABLE=4
uint16 FLAG_FORCE_ENABLED=8
uint16 FLAG_WRENCH_APPLIED=16
uint16 FLAG_WALL_CONTACT=32
uint16 FLAG_PROGRAM_ACTIVE=64
uint16 FLAG_DEADLINE_MISSED=128
uint16 FLAG_SATURATED=256

std_msgs/Header header
float64 t                  # device time of the sample [s]
float64 t_mono             # the host's CLOCK_MONOTONIC just before the cycle's device read [s]
uint64 seq                 # message number of this publisher, from 0
uint64 cycle               # engine cycle of the sample
uint8 state                # STATE_*
uint8 fault                # FAULT_*
uint16 flags               # FLAG_* bits
bool valid                 # flags & FLAG_ESTIMATE_VALID
float64[7] qdd             # joint accelerations of the primary estimate [rad/s^2]
float64 gripper_angle      # q7 [rad]
float64 gripper_rate       # qd7 [rad/s]
geometry_msgs/Wrench wrench_applied  # rendered at the handle: force [N], torque [N m]
