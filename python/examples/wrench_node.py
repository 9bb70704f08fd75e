"""An rclpy node that turns a wrench topic into motor forces with guppy_control.Allocator.

    python python/examples/wrench_node.py --ros-args -p params_file:=config/guppy.yaml

Subscribes `wrench` (geometry_msgs/Wrench, body FLU: N and N m) and publishes the allocated
thrust of each motor (N) on `motor_forces` (std_msgs/Float64MultiArray, motor order of the
params file) and the achieved wrench on `wrench_achieved`. The allocator is warm-started from
one message to the next, as the controller runs it. Needs a ROS 2 installation (rclpy).
"""

import numpy as np
import rclpy
from geometry_msgs.msg import Wrench
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray

import guppy_control as gc


class WrenchToMotorForces(Node):
    def __init__(self):
        super().__init__("wrench_to_motor_forces")
        path = self.declare_parameter("params_file", "config/guppy.yaml").value
        self.allocator = gc.Allocator(gc.Params.from_file(path))
        self.forces = self.create_publisher(Float64MultiArray, "motor_forces", 10)
        self.achieved = self.create_publisher(Wrench, "wrench_achieved", 10)
        self.create_subscription(Wrench, "wrench", self.on_wrench, 10)

    def on_wrench(self, msg):
        f, t = msg.force, msg.torque
        result = self.allocator.solve(np.array([f.x, f.y, f.z, t.x, t.y, t.z]))
        if result.status != "optimal":
            self.get_logger().warn(f"allocation {result.status}")
        self.forces.publish(Float64MultiArray(data=result.thrust.tolist()))
        a = result.achieved
        out = Wrench()
        out.force.x, out.force.y, out.force.z = a[0], a[1], a[2]
        out.torque.x, out.torque.y, out.torque.z = a[3], a[4], a[5]
        self.achieved.publish(out)


def main():
    rclpy.init()
    node = WrenchToMotorForces()
    try:
        rclpy.spin(node)
    finally:
        node.destroy_node()
        rclpy.shutdown()


if __name__ == "__main__":
    main()
