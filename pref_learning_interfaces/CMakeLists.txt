cmake_minimum_required(VERSION 3.16)
project(pref_learning_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(nav_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Query.msg"
  "msg/LearnerStatus.msg"
  "msg/PlanRequest.msg"
  "msg/PlanReply.msg"
  "srv/Answer.srv"
  "srv/Undo.srv"
  "srv/GetStatus.srv"
  "srv/ComputePaths.srv"
  "action/LearnPreference.action"
  DEPENDENCIES builtin_interfaces geometry_msgs nav_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
