<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>robian_control</name>
  <version>0.1.0</version>
  <description>Gait player, retargeted walking pattern, ZMP estimation and the ZMP controller of the moving masses.</description>
  <maintainer email="maintainers@robian.example.org">Robian maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>robian_msgs_py</exec_depend>
  <exec_depend>robian_sim</exec_depend>
  <exec_depend>robian_gse</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
