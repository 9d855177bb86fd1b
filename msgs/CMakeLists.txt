cmake_minimum_required(VERSION 3.8)
project(oil_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/CarControl.msg"
  "msg/UavControl.msg"
  "msg/ControlModel.msg"
  "msg/OilStatus.msg"
  "msg/TrackInfo.msg"
  "msg/SimControl.msg"
  "msg/SimControlResult.msg"
  "msg/SimStep.msg"
  "msg/ModelStatus.msg"
  "msg/SimEvent.msg"
  "msg/RolloutRequest.msg"
  "msg/RolloutResult.msg"
  "msg/RolloutWorker.msg"
  "srv/ResetVehicle.srv"
  "srv/StepFrames.srv"
  DEPENDENCIES std_msgs geometry_msgs builtin_interfaces
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
