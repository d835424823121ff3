# Controllers, model errors and their kinematics, each held to theory.md on the Simbody plant.
foreach(t model_error kinematics joint_controllers task_controllers pose_tasks pose_theory)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/test_${t}.cpp")
    add_executable(test_${t} test_${t}.cpp)
    target_link_libraries(test_${t} PRIVATE osclab_engine osclab_test_main osclab_warnings)
    catch_discover_tests(test_${t})
  endif()
endforeach()
