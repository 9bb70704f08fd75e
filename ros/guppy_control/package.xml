<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>guppy_control</name>
  <version>0.1.0</version>
  <description>guppy-control's control_chassis node (8 T200 thrusters over SocketCAN) and its simulator node, built from the Rust workspace with cargo.</description>
  <maintainer email="guppy-control@users.noreply.github.com">Guppycontrol maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <exec_depend>guppy_msgs</exec_depend>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
