# A 6-D Cartesian impedance command from the executor to a robot's controller (base frame),
# version 2 of ImpedanceCommand (which stays as it was). Until the next command the robot
# applies, at the reference point, the wrench w = (F, tau) = K e - D (v, omega) with
# e = (x* - x, log(q* q^-1)): the position error and the rotation vector (shortest path)
# from the current orientation to the set-point's, never Euler angles. With no command for
# its timeout, or on HOLD, it stops following and holds the tool still.
# `version` is where version 1 has its `mode`: a version-1 reader refuses every version-2
# command (unknown mode 2) instead of following it.
uint8 VERSION=2
uint8 MODE_HOLD=0
uint8 MODE_IMPEDANCE=1
std_msgs/Header header
uint8 version
uint8 mode
geometry_msgs/Pose setpoint
geometry_msgs/Point reference_point
float64[36] stiffness
float64[36] damping
string execution_id
