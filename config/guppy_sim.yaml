# control_chassis node parameters for simulation, layered over a vehicle's params file:
#   guppy node --params config/guppy.yaml --params config/guppy_sim.yaml --no-can
# (later files override earlier ones, parameter by parameter, as in ROS 2).
#
# The hardware file (config/guppy.yaml) leaves initial_state at its default, DISABLED: on the
# vehicle nothing thrusts until the state manager publishes a driving state on /state. In
# simulation there may be no state manager, so the node starts HOLDING.
control_chassis:
  ros__parameters:
    initial_state: "HOLDING"   # state until a /state message arrives
    cmd_timeout: 0.5           # s: an older /cmd_vel counts as a zero command (hold)
    odom_timeout: 0.25         # s: older odometry gives zero thrust and ERROR diagnostics
    odom_topic: "/odometry/filtered"
    sim_publish_hz: 100.0      # Hz: /sim/motor_forces/m_i and the wrench topics
