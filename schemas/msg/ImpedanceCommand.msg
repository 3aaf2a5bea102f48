# A Cartesian impedance command from the executor to a robot's controller (base frame).
# Until the next command the robot applies F = K (x* - x) - D xdot at its own rate;
# with no command for its timeout, or on HOLD, it stops following and holds the tool still.
uint8 MODE_HOLD=0
uint8 MODE_IMPEDANCE=1
std_msgs/Header header
uint8 mode
geometry_msgs/Point setpoint
float64[9] stiffness
float64[9] damping
string execution_id
