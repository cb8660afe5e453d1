# Unit tests per module (label "unit"), end-to-end tests (label "e2e"; heavy ones also "heavy").
foreach(module IN LISTS AQUAEV_MODULES)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/unit/${module}/CMakeLists.txt")
    add_subdirectory(unit/${module})
  endif()
endforeach()
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/e2e/CMakeLists.txt")
  add_subdirectory(e2e)
endif()
if(AQUAEV_HAVE_ROS)
  add_subdirectory(ros)  # the live node (label "ros"); absent without the ROS packages
endif()
