add_subdirectory(core)
add_subdirectory(sim)
add_subdirectory(accuracy)
if(TOF_BUILD_SERVICE)
  add_subdirectory(service)
  add_subdirectory(client)
  add_subdirectory(deploy)
  add_subdirectory(fuzz)  # fuzz targets, or their regression replays
endif()
