<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>cdpr_fk_ros</name>
  <version>0.1.0</version>
  <description>
    Forward geometrico-static estimation (platform pose and cable tensions) for
    under-constrained suspended cable-driven parallel robots with elastic cables, from winch
    encoder lengths and the external wrench: the unsupervised neural network (UFKNN) of
    Mishra and Caro, warm-started on every message, with a Levenberg-Marquardt baseline,
    straight or sagging (catenary) cables, and the covariance of every estimate.
  </description>
  <maintainer email="maintainers@cdpr-fk-ros.org">cdpr_fk_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>ament_flake8</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
