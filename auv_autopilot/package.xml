<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>auv_autopilot</name>
  <version>0.1.0</version>
  <description>MIMO sliding-mode autopilot of Cottle (1993), pure core and autopilot node.</description>
  <maintainer email="maintainers@example.org">AUV stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>auv_common</exec_depend>
  <exec_depend>auv_dynamics</exec_depend>
  <exec_depend>auv_guidance</exec_depend>
  <exec_depend>auv_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
