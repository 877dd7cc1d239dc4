<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vehicle_sim</name>
  <version>0.1.0</version>
  <description>Truth simulation of the X-33-like launch vehicle (Calise, Melamed &amp; Lee 1998,
    Sec. IV): atmosphere, aerodynamics, gravity, winds, engine logic, RK4 simulator and the
    ROS node that owns /clock.</description>
  <maintainer email="ascent@example.com">ascent guidance team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>ascent_msgs</exec_depend>
  <exec_depend>python3-numba</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
