<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ascent_guidance</name>
  <version>0.1.0</version>
  <description>HG (hybrid analytic/numerical) closed-loop optimal ascent guidance
    (Calise, Melamed &amp; Lee, JGCD 1998): nondimensional core, offline runner,
    and the navigation and guidance ROS nodes.</description>
  <maintainer email="ascent@example.com">ascent guidance team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>ascent_msgs</exec_depend>
  <exec_depend>vehicle_sim</exec_depend>
  <exec_depend>python3-numba</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
