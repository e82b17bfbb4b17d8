<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <!-- A TEST DOUBLE of Nav2's nav2_msgs (two of its actions, same names and field layout as
       Jazzy's nav2_msgs 1.3.x). Built by the tests into a cache folder only; never install it
       where it could shadow a real Nav2. -->
  <name>nav2_msgs</name>
  <version>0.0.0</version>
  <description>Test double of Nav2's FollowPath and ComputePathToPose actions.</description>
  <maintainer email="pref-learning@example.com">pref_learning_ros maintainers</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>std_msgs</depend>
  <depend>action_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
