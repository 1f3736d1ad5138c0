cmake_minimum_required(VERSION 3.16)
project(auv_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ActuatorCommand.msg"
  "msg/GuidanceReference.msg"
  "msg/SonarDetection.msg"
  "msg/SonarDetections.msg"
  "msg/MineEstimate.msg"
  "msg/MineEstimates.msg"
  "msg/SlidingModeStatus.msg"
  DEPENDENCIES std_msgs
)

# The PyPI wheels export *__rosidl_generator_py targets whose include directories point at
# their build machine (/opt/python/...); CMake's generate step rejects non-existent paths.
# Filter those entries out (harmless on a normal ROS install, where every path exists).
foreach(_dep std_msgs builtin_interfaces)
  foreach(_suffix rosidl_generator_py rosidl_typesupport_c rosidl_generator_c)
    set(_target "${_dep}::${_dep}__${_suffix}")
    if(TARGET ${_target})
      get_target_property(_incs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
      if(_incs)
        set(_kept "")
        foreach(_inc IN LISTS _incs)
          if(_inc MATCHES "^\\$<" OR EXISTS "${_inc}")
            list(APPEND _kept "${_inc}")
          endif()
        endforeach()
        set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
      endif()
    endif()
  endforeach()
endforeach()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
