cmake_minimum_required(VERSION 3.16)
project(planetary_perception)

# Release with warnings unless told otherwise (catkin build -DCMAKE_BUILD_TYPE=Debug).
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
add_compile_options(-Wall -Wextra)

# ROS packages: used by the glue library and the nodes only.
find_package(catkin REQUIRED COMPONENTS
  actionlib
  actionlib_msgs
  cv_bridge
  diagnostic_updater
  geometry_msgs
  image_transport
  message_filters
  message_generation
  nav_msgs
  pcl_conversions
  rosbag
  roscpp
  sensor_msgs
  std_msgs
  std_srvs
  tf2
  tf2_msgs
  tf2_ros
)

# Libraries the ROS-free modules may use.
find_package(Eigen3 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS calib3d core dnn features2d imgcodecs imgproc ximgproc)
find_package(PCL REQUIRED COMPONENTS common io kdtree registration search)
find_package(octomap REQUIRED)
find_package(Ceres REQUIRED)
find_package(GDAL REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)
# FFTW (single precision) for SeqSLAM's correlations: 3 to 5 times faster than cv::dft here.
find_path(FFTW3_INCLUDE_DIR fftw3.h REQUIRED)
find_library(FFTW3F_LIBRARY fftw3f REQUIRED)

# ---- interfaces ---------------------------------------------------------------------------------
add_message_files(FILES
  Registration2D.msg
  ServoError.msg
  SkylineFix.msg
  TubeLocalization.msg
  TubePose.msg
)
add_service_files(FILES
  ExportDem.srv
  LocalizeSkyline.srv
  LocalizeTube.srv
  SaveMap.srv
)
add_action_files(FILES
  ServoToTarget.action
)
generate_messages(DEPENDENCIES actionlib_msgs geometry_msgs sensor_msgs std_msgs)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_common ${PROJECT_NAME}_dense_mapping ${PROJECT_NAME}_ros ${PROJECT_NAME}_segmentation
    ${PROJECT_NAME}_skyline_localization ${PROJECT_NAME}_stereo_slam
    ${PROJECT_NAME}_tube_localization ${PROJECT_NAME}_world
  CATKIN_DEPENDS
    actionlib
    actionlib_msgs
    cv_bridge
    geometry_msgs
    image_transport
    message_runtime
    nav_msgs
    pcl_conversions
    rosbag
    roscpp
    sensor_msgs
    std_msgs
    std_srvs
    tf2
    tf2_msgs
    tf2_ros
  DEPENDS EIGEN3 GDAL OCTOMAP OpenCV PCL YAML_CPP
)

# All of Debian's ROS headers sit in /usr/include beside OpenCV's and Eigen's, so include paths
# cannot keep ROS out of the modules: test_ros_free checks their includes and linked libraries.
include_directories(include)
include_directories(SYSTEM ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS} ${PCL_INCLUDE_DIRS})

# ---- ROS-free module libraries: ${PROJECT_NAME}_<module> from src/<module>/ ----------------------
# Each links only OpenCV, Eigen, Ceres, PCL, OctoMap, GDAL and yaml-cpp, never ${catkin_LIBRARIES}.
set(PP_MODULES common dense_mapping segmentation skyline_localization stereo_slam toolpoint_servoing tube_localization world)

add_library(${PROJECT_NAME}_common
  src/common/camera_info_io.cpp
  src/common/camera_model.cpp
  src/common/cli.cpp
  src/common/config.cpp
  src/common/dem.cpp
  src/common/memory.cpp
  src/common/pose_yaml.cpp
  src/common/progress.cpp
  src/common/rotation_averaging.cpp
  src/common/se3.cpp
  src/common/static_frames.cpp
  src/common/tube_error.cpp
)
target_link_libraries(${PROJECT_NAME}_common PUBLIC ${OpenCV_LIBRARIES} GDAL::GDAL yaml-cpp)

# Dense mapping: keyframe disparity fused into a voxel map and an OctoMap; DEM, hillshade, accuracy.
add_library(${PROJECT_NAME}_dense_mapping
  src/dense_mapping/cloud.cpp
  src/dense_mapping/dem.cpp
  src/dense_mapping/dense_map.cpp
  src/dense_mapping/map_evaluation.cpp
  src/dense_mapping/occupancy_map.cpp
  src/dense_mapping/voxel_map.cpp
)
target_link_libraries(${PROJECT_NAME}_dense_mapping PUBLIC ${PROJECT_NAME}_common ${PROJECT_NAME}_stereo_slam
  ${OpenCV_LIBRARIES} ${OCTOMAP_LIBRARIES} ${PCL_LIBRARIES} yaml-cpp)

# Segmentation: trained networks (ONNX) run with OpenCV dnn.
add_library(${PROJECT_NAME}_segmentation
  src/segmentation/evaluation.cpp
  src/segmentation/segmenter.cpp
)
target_link_libraries(${PROJECT_NAME}_segmentation PUBLIC ${PROJECT_NAME}_common ${OpenCV_LIBRARIES} yaml-cpp)

# Skyline global localization: DEM panoramas, skyline delineation, matching on a candidate grid.
add_library(${PROJECT_NAME}_skyline_localization
  src/skyline_localization/database.cpp
  src/skyline_localization/delineation.cpp
  src/skyline_localization/dem.cpp
  src/skyline_localization/matching.cpp
  src/skyline_localization/panorama.cpp
  src/skyline_localization/queries.cpp
)
target_link_libraries(${PROJECT_NAME}_skyline_localization PUBLIC ${PROJECT_NAME}_common ${OpenCV_LIBRARIES} GDAL::GDAL
  Threads::Threads yaml-cpp)

# Stereo SLAM: disparity-aided stereo tracking, keyframes, bundle adjustment, loop closure.
add_library(${PROJECT_NAME}_stereo_slam
  src/stereo_slam/bundle_adjustment.cpp
  src/stereo_slam/datasets.cpp
  src/stereo_slam/disparity.cpp
  src/stereo_slam/features.cpp
  src/stereo_slam/map.cpp
  src/stereo_slam/place_recognition.cpp
  src/stereo_slam/pose_graph.cpp
  src/stereo_slam/rectification.cpp
  src/stereo_slam/slam.cpp
  src/stereo_slam/slam_options.cpp
  src/stereo_slam/trajectory.cpp
)
target_link_libraries(${PROJECT_NAME}_stereo_slam PUBLIC ${PROJECT_NAME}_common ${OpenCV_LIBRARIES} Ceres::ceres
  yaml-cpp)

# Toolpoint servoing: SeqSLAM / feature registration with MSAC, the servo controller.
add_library(${PROJECT_NAME}_toolpoint_servoing
  src/toolpoint_servoing/features.cpp
  src/toolpoint_servoing/msac.cpp
  src/toolpoint_servoing/registration.cpp
  src/toolpoint_servoing/seqslam.cpp
  src/toolpoint_servoing/servo.cpp
  src/toolpoint_servoing/servo_geometry.cpp
  src/toolpoint_servoing/view_chain.cpp
)
target_link_libraries(${PROJECT_NAME}_toolpoint_servoing PUBLIC ${PROJECT_NAME}_common ${OpenCV_LIBRARIES}
  Threads::Threads PRIVATE ${FFTW3F_LIBRARY})
target_include_directories(${PROJECT_NAME}_toolpoint_servoing SYSTEM PRIVATE ${FFTW3_INCLUDE_DIR})

# Terrain-relative tube localization: circular stereo matching on rocks, relative pose.
add_library(${PROJECT_NAME}_tube_localization
  src/tube_localization/benchmark.cpp
  src/tube_localization/depot_map.cpp
  src/tube_localization/localizer.cpp
  src/tube_localization/stereo_matching.cpp
  src/tube_localization/stereo_motion.cpp
)
target_link_libraries(${PROJECT_NAME}_tube_localization PUBLIC ${PROJECT_NAME}_common ${OpenCV_LIBRARIES} Ceres::ceres
  yaml-cpp)

# The synthetic planetary world: scenes, renderer, rigs, datasets.
add_library(${PROJECT_NAME}_world
  src/world/capture_grid.cpp
  src/world/closeup.cpp
  src/world/depot_publisher_config.cpp
  src/world/export.cpp
  src/world/horizon_views.cpp
  src/world/noise.cpp
  src/world/renderer.cpp
  src/world/rigs.cpp
  src/world/scene.cpp
  src/world/sequence.cpp
  src/world/simulated_arm.cpp
)
target_link_libraries(${PROJECT_NAME}_world PUBLIC
  ${PROJECT_NAME}_common ${OpenCV_LIBRARIES} ${PCL_LIBRARIES} GDAL::GDAL Threads::Threads)

# ---- ROS glue library: with nodes/, the only code that includes ROS headers --------------------
add_library(${PROJECT_NAME}_ros
  src/ros/activity.cpp
  src/ros/conversions.cpp
  src/ros/param_loader.cpp
  src/ros/tf_lookup.cpp
)
target_link_libraries(${PROJECT_NAME}_ros PUBLIC
  ${PROJECT_NAME}_common ${catkin_LIBRARIES} ${OpenCV_LIBRARIES} ${PCL_LIBRARIES})
add_dependencies(${PROJECT_NAME}_ros ${PROJECT_NAME}_generate_messages_cpp ${catkin_EXPORTED_TARGETS})

# ---- nodes ---------------------------------------------------------------------------------------
set(PP_NODES demo_report depot_publisher rover_frames segmentation simulated_arm skyline_localization
  skyline_query_publisher stereo_slam toolpoint_servo tube_localization)
foreach(node ${PP_NODES})
  add_executable(${node} nodes/${node}_node.cpp)
  target_link_libraries(${node} ${PROJECT_NAME}_ros)
endforeach()
target_link_libraries(depot_publisher ${PROJECT_NAME}_world)
target_link_libraries(demo_report ${PROJECT_NAME}_toolpoint_servoing)
target_link_libraries(segmentation ${PROJECT_NAME}_segmentation)
target_link_libraries(simulated_arm ${PROJECT_NAME}_world)
target_link_libraries(skyline_localization ${PROJECT_NAME}_skyline_localization)
target_link_libraries(skyline_query_publisher ${PROJECT_NAME}_skyline_localization)
target_link_libraries(stereo_slam ${PROJECT_NAME}_dense_mapping)
target_link_libraries(toolpoint_servo ${PROJECT_NAME}_toolpoint_servoing)
target_link_libraries(tube_localization ${PROJECT_NAME}_segmentation ${PROJECT_NAME}_tube_localization)

# ---- command-line tools (ROS-free ones link only the modules) -------------------------------------
set(PP_TOOLS world_capture_grid world_closeups world_export world_horizon_views world_render)
foreach(tool ${PP_TOOLS})
  add_executable(${tool} tools/${tool}.cpp)
  target_link_libraries(${tool} ${PROJECT_NAME}_world)
endforeach()
foreach(tool depot_map_build tube_localization_eval)
  add_executable(${tool} tools/${tool}.cpp)
  target_link_libraries(${tool} ${PROJECT_NAME}_tube_localization ${PROJECT_NAME}_world)
endforeach()
add_executable(skyline_database_build tools/skyline_database_build.cpp)
target_link_libraries(skyline_database_build ${PROJECT_NAME}_skyline_localization)
foreach(tool skyline_render_queries skyline_localization_eval)
  add_executable(${tool} tools/${tool}.cpp)
  target_link_libraries(${tool} ${PROJECT_NAME}_skyline_localization ${PROJECT_NAME}_segmentation ${PROJECT_NAME}_world)
endforeach()
add_executable(segmentation_eval tools/segmentation_eval.cpp)
target_link_libraries(segmentation_eval ${PROJECT_NAME}_segmentation)

# Benchmarks (make bench).
add_executable(segmentation_bench bench/segmentation_bench.cpp)
target_link_libraries(segmentation_bench ${PROJECT_NAME}_segmentation ${PROJECT_NAME}_world)
add_executable(skyline_localization_bench bench/skyline_localization_bench.cpp)
target_link_libraries(skyline_localization_bench ${PROJECT_NAME}_skyline_localization)
add_executable(toolpoint_registration_bench bench/toolpoint_registration_bench.cpp)
target_link_libraries(toolpoint_registration_bench ${PROJECT_NAME}_toolpoint_servoing ${PROJECT_NAME}_world)
add_executable(toolpoint_registration_eval tools/toolpoint_registration_eval.cpp)
target_link_libraries(toolpoint_registration_eval ${PROJECT_NAME}_toolpoint_servoing ${PROJECT_NAME}_world)
add_executable(toolpoint_servo_trials tools/toolpoint_servo_trials.cpp)
target_link_libraries(toolpoint_servo_trials ${PROJECT_NAME}_toolpoint_servoing ${PROJECT_NAME}_world Threads::Threads)

add_executable(stereo_slam_bench bench/stereo_slam_bench.cpp)
target_link_libraries(stereo_slam_bench ${PROJECT_NAME}_stereo_slam ${PROJECT_NAME}_world)
add_executable(stereo_slam_vocabulary tools/stereo_slam_vocabulary.cpp)
target_link_libraries(stereo_slam_vocabulary ${PROJECT_NAME}_stereo_slam)
add_executable(dense_mapping_bench bench/dense_mapping_bench.cpp)
target_link_libraries(dense_mapping_bench ${PROJECT_NAME}_dense_mapping ${PROJECT_NAME}_world)
add_executable(dense_map_eval tools/dense_map_eval.cpp)
target_link_libraries(dense_map_eval ${PROJECT_NAME}_dense_mapping ${PROJECT_NAME}_world)
add_executable(disparity_eval tools/disparity_eval.cpp)
target_link_libraries(disparity_eval ${PROJECT_NAME}_stereo_slam)
add_executable(tube_localization_bench bench/tube_localization_bench.cpp)
target_link_libraries(tube_localization_bench ${PROJECT_NAME}_tube_localization ${PROJECT_NAME}_world)
add_executable(world_bench bench/world_bench.cpp)
target_link_libraries(world_bench ${PROJECT_NAME}_world)

# Tools that also write ROS files (bags).
set(PP_ROS_TOOLS world_sequence)
foreach(tool ${PP_ROS_TOOLS})
  add_executable(${tool} tools/${tool}.cpp)
  target_link_libraries(${tool} ${PROJECT_NAME}_world ${PROJECT_NAME}_ros)
endforeach()
# Runs the SLAM on datasets (EuRoC, KITTI, the world's) and on bags.
add_executable(stereo_slam_eval tools/stereo_slam_eval.cpp)
target_link_libraries(stereo_slam_eval ${PROJECT_NAME}_stereo_slam ${PROJECT_NAME}_ros)

# ---- install -----------------------------------------------------------------------------------
set(PP_EXECUTABLES ${PP_NODES} ${PP_TOOLS} ${PP_ROS_TOOLS} dense_map_eval dense_mapping_bench depot_map_build disparity_eval segmentation_bench segmentation_eval skyline_database_build
  skyline_localization_bench skyline_localization_eval skyline_render_queries stereo_slam_bench stereo_slam_eval stereo_slam_vocabulary toolpoint_registration_bench toolpoint_registration_eval toolpoint_servo_trials tube_localization_bench tube_localization_eval world_bench)
list(SORT PP_EXECUTABLES)
install(TARGETS ${PP_EXECUTABLES}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(TARGETS ${PROJECT_NAME}_common ${PROJECT_NAME}_dense_mapping ${PROJECT_NAME}_ros ${PROJECT_NAME}_segmentation ${PROJECT_NAME}_skyline_localization
  ${PROJECT_NAME}_stereo_slam
  ${PROJECT_NAME}_toolpoint_servoing ${PROJECT_NAME}_tube_localization ${PROJECT_NAME}_world
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/
  DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY config launch rviz
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# roslaunch runs the env-loader on a second computer (pipeline.launch's machine "compute"; from an
# install space, compute_env_loader:=<prefix>/lib/planetary_perception/env_loader.sh).
install(PROGRAMS scripts/env_loader.sh
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# ---- tests -------------------------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  set(PP_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})

  catkin_add_gtest(test_common
    test/unit/common/test_camera_info_io.cpp
    test/unit/common/test_camera_model.cpp
    test/unit/common/test_cli.cpp
    test/unit/common/test_config.cpp
    test/unit/common/test_memory.cpp
    test/unit/common/test_rotation_averaging.cpp
    test/unit/common/test_se3.cpp
    test/unit/common/test_static_frames.cpp
    test/unit/common/test_tube_error.cpp
  )
  target_link_libraries(test_common ${PROJECT_NAME}_common gtest_main)
  target_compile_definitions(test_common PRIVATE PP_SOURCE_DIR="${PP_SOURCE_DIR}")

  catkin_add_gtest(test_world
    test/unit/world/test_capture_grid.cpp
    test/unit/world/test_products.cpp
    test/unit/world/test_renderer.cpp
    test/unit/world/test_scene.cpp
    test/unit/world/test_simulated_arm.cpp
  )
  target_link_libraries(test_world ${PROJECT_NAME}_world gtest_main)

  catkin_add_gtest(test_tube_localization test/unit/tube_localization/test_benchmark.cpp
    test/unit/tube_localization/test_localizer.cpp
    test/unit/tube_localization/test_stereo_motion.cpp)
  target_link_libraries(test_tube_localization ${PROJECT_NAME}_tube_localization ${PROJECT_NAME}_world gtest_main)

  catkin_add_gtest(test_toolpoint_servoing
    test/unit/toolpoint_servoing/test_registration.cpp
    test/unit/toolpoint_servoing/test_servo.cpp
    test/unit/toolpoint_servoing/test_view_chain.cpp
  )
  target_link_libraries(test_toolpoint_servoing ${PROJECT_NAME}_toolpoint_servoing ${PROJECT_NAME}_world gtest_main)
  target_compile_definitions(test_toolpoint_servoing PRIVATE PP_SHARED_DATA_DIR="${PP_SOURCE_DIR}/../shared/data")
  # The servo node's geometry (priors from tf, target views, true errors) on the simulated arm.
  catkin_add_gtest(test_servo_geometry test/unit/toolpoint_servoing/test_servo_geometry.cpp)
  target_link_libraries(test_servo_geometry ${PROJECT_NAME}_toolpoint_servoing ${PROJECT_NAME}_world gtest_main)

  catkin_add_gtest(test_dense_mapping
    test/unit/dense_mapping/test_cloud.cpp
    test/unit/dense_mapping/test_dem.cpp
    test/unit/dense_mapping/test_dense_map.cpp
    test/unit/dense_mapping/test_map_evaluation.cpp
    test/unit/dense_mapping/test_occupancy_map.cpp
    test/unit/dense_mapping/test_voxel_map.cpp
  )
  target_link_libraries(test_dense_mapping ${PROJECT_NAME}_dense_mapping ${PROJECT_NAME}_world gtest_main)
  target_compile_definitions(test_dense_mapping PRIVATE PP_SOURCE_DIR="${PP_SOURCE_DIR}"
    PP_SHARED_DATA_DIR="${PP_SOURCE_DIR}/../shared/data")

  catkin_add_gtest(test_stereo_slam
    test/unit/stereo_slam/test_bundle_adjustment.cpp
    test/unit/stereo_slam/test_datasets.cpp
    test/unit/stereo_slam/test_disparity.cpp
    test/unit/stereo_slam/test_features.cpp
    test/unit/stereo_slam/test_place_recognition.cpp
    test/unit/stereo_slam/test_pose_graph.cpp
    test/unit/stereo_slam/test_rectification.cpp
    test/unit/stereo_slam/test_slam.cpp
    test/unit/stereo_slam/test_trajectory.cpp
  )
  target_link_libraries(test_stereo_slam ${PROJECT_NAME}_stereo_slam ${PROJECT_NAME}_world gtest_main)
  target_compile_definitions(test_stereo_slam PRIVATE PP_SOURCE_DIR="${PP_SOURCE_DIR}"
    PP_SHARED_DATA_DIR="${PP_SOURCE_DIR}/../shared/data")

  catkin_add_gtest(test_skyline_localization
    test/unit/skyline_localization/test_delineation.cpp
    test/unit/skyline_localization/test_dem.cpp
    test/unit/skyline_localization/test_matching.cpp
    test/unit/skyline_localization/test_panorama.cpp
  )
  target_link_libraries(test_skyline_localization ${PROJECT_NAME}_skyline_localization ${PROJECT_NAME}_world gtest_main)
  target_compile_definitions(test_skyline_localization PRIVATE PP_SHARED_DATA_DIR="${PP_SOURCE_DIR}/../shared/data")

  # Every shipped config/*.yaml loads; every test/config/bad/*.yaml is rejected naming its key.
  catkin_add_gtest(test_configs test/unit/test_configs.cpp)
  target_link_libraries(test_configs ${PROJECT_NAME}_dense_mapping ${PROJECT_NAME}_skyline_localization
    ${PROJECT_NAME}_toolpoint_servoing ${PROJECT_NAME}_world gtest_main)
  target_compile_definitions(test_configs PRIVATE PP_SOURCE_DIR="${PP_SOURCE_DIR}")

  # No module file includes a ROS header and no module library links a ROS library.
  set(PP_MODULE_LIBS "")
  foreach(module ${PP_MODULES})
    list(APPEND PP_MODULE_LIBS "$<TARGET_FILE:${PROJECT_NAME}_${module}>")
  endforeach()
  string(REPLACE ";" "," PP_MODULES_CSV "${PP_MODULES}")
  string(REPLACE ";" "," PP_MODULE_LIBS_CSV "${PP_MODULE_LIBS}")
  catkin_add_gtest(test_ros_free test/unit/test_ros_free.cpp)
  target_link_libraries(test_ros_free gtest_main)
  target_compile_definitions(test_ros_free PRIVATE
    PP_SOURCE_DIR="${PP_SOURCE_DIR}" PP_MODULES="${PP_MODULES_CSV}" PP_MODULE_LIBS="${PP_MODULE_LIBS_CSV}")
  foreach(module ${PP_MODULES})
    add_dependencies(test_ros_free ${PROJECT_NAME}_${module})
  endforeach()

  # debian-packages.txt covers every header the compiler read and every library the programs load.
  set(PP_BINARIES "")
  foreach(target ${PP_NODES} ${PROJECT_NAME}_ros)
    string(APPEND PP_BINARIES " '$<TARGET_FILE:${target}>'")
  endforeach()
  catkin_add_gtest(test_package_list test/unit/test_package_list.cpp)
  target_link_libraries(test_package_list gtest_main)
  target_compile_definitions(test_package_list PRIVATE
    PP_SOURCE_DIR="${PP_SOURCE_DIR}" PP_BUILD_DIR="${CMAKE_BINARY_DIR}" PP_BINARIES="${PP_BINARIES}")
  add_dependencies(test_package_list ${PP_NODES})

  catkin_add_gtest(test_lint test/unit/test_lint.cpp)
  target_link_libraries(test_lint gtest_main)
  target_compile_definitions(test_lint PRIVATE PP_SOURCE_DIR="${PP_SOURCE_DIR}")

  catkin_add_gtest(test_launch_files test/unit/test_launch_files.cpp)
  target_link_libraries(test_launch_files gtest_main)
  target_compile_definitions(test_launch_files PRIVATE PP_SOURCE_DIR="${PP_SOURCE_DIR}")
  add_dependencies(test_launch_files ${PP_NODES})

  catkin_add_gtest(test_ros_glue
    test/unit/ros/test_activity.cpp
    test/unit/ros/test_conversions.cpp
    test/unit/ros/test_param_loader.cpp
    test/unit/ros/test_tf_listener.cpp
  )
  target_link_libraries(test_ros_glue ${PROJECT_NAME}_ros gtest_main)

  # The data the tests use, made by the build. Each rostest takes this folder as its one path argument:
  # add_rostest puts launch arguments into target and folder names, and full paths there outgrow a file
  # name's 255 bytes in a long checkout path (test_lint checks it).
  set(PP_TEST_DATA ${CMAKE_BINARY_DIR}/test_data)
  # A small capture dataset for the tests.
  set(PP_TEST_DEPOT ${CMAKE_BINARY_DIR}/test_data/depot)
  add_custom_command(OUTPUT ${PP_TEST_DEPOT}/index.yaml
    COMMAND world_capture_grid --out ${PP_TEST_DEPOT} --densities sparse --distances 1,2 --angles 0,90,180
      --heights 1.6 --lights all,east --rigs grasshopper --scale 0.1 --quiet
    DEPENDS world_capture_grid
    COMMENT "Rendering the test depot")
  add_custom_target(pp_test_depot DEPENDS ${PP_TEST_DEPOT}/index.yaml)

  # (add_rostest_gtest cannot pass launch arguments: the executable and the rostest separately.)
  add_executable(test_depot_publisher_node EXCLUDE_FROM_ALL test/ros/test_depot_publisher.cpp)
  target_link_libraries(test_depot_publisher_node ${GTEST_LIBRARIES} ${PROJECT_NAME}_ros ${PROJECT_NAME}_world)
  target_compile_definitions(test_depot_publisher_node PRIVATE DEPOT_PUBLISHER_BIN="$<TARGET_FILE:depot_publisher>")
  add_dependencies(test_depot_publisher_node depot_publisher pp_test_depot)
  add_dependencies(tests test_depot_publisher_node)
  add_rostest(test/ros/depot_publisher.test ARGS test_data:=${PP_TEST_DATA} DEPENDENCIES test_depot_publisher_node)

  # A dense capture set at half resolution and its depot map (references at 70 and 90 degrees).
  set(PP_TEST_TUBE_DEPOT ${CMAKE_BINARY_DIR}/test_data/tube_depot)
  add_custom_command(OUTPUT ${PP_TEST_TUBE_DEPOT}/depot_map/depot_map.yaml
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${PP_TEST_TUBE_DEPOT}
    COMMAND world_capture_grid --out ${PP_TEST_TUBE_DEPOT}/captures --densities dense --distances 1
      --angles 70,80,90 --heights 1.6 --lights all --rigs grasshopper --scale 0.5 --no-depth --quiet
    COMMAND depot_map_build --data ${PP_TEST_TUBE_DEPOT}/captures --out ${PP_TEST_TUBE_DEPOT}/depot_map
      --angles 70,90 > /dev/null
    DEPENDS world_capture_grid depot_map_build
    COMMENT "Rendering the tube localization test depot and its depot map")
  add_custom_target(pp_test_tube_depot DEPENDS ${PP_TEST_TUBE_DEPOT}/depot_map/depot_map.yaml)
  # Opposing light: a north-lit reference at 80 degrees, the Fetch pair lit from the south.
  set(PP_TEST_TUBE_LIGHT ${CMAKE_BINARY_DIR}/test_data/tube_depot_light)
  add_custom_command(OUTPUT ${PP_TEST_TUBE_LIGHT}/depot_map/depot_map.yaml
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${PP_TEST_TUBE_LIGHT}
    COMMAND world_capture_grid --out ${PP_TEST_TUBE_LIGHT}/captures --densities dense --distances 1
      --angles 80 --heights 1.6 --lights north,south --rigs grasshopper --scale 0.5 --no-depth --quiet
    COMMAND depot_map_build --data ${PP_TEST_TUBE_LIGHT}/captures --out ${PP_TEST_TUBE_LIGHT}/depot_map
      --light north > /dev/null
    DEPENDS world_capture_grid depot_map_build
    COMMENT "Rendering the tube localization test depot under opposing light")
  add_custom_target(pp_test_tube_depot_light DEPENDS ${PP_TEST_TUBE_LIGHT}/depot_map/depot_map.yaml)
  add_executable(test_tube_localization_node EXCLUDE_FROM_ALL test/ros/test_tube_localization.cpp)
  target_link_libraries(test_tube_localization_node ${GTEST_LIBRARIES} ${PROJECT_NAME}_ros
    ${PROJECT_NAME}_tube_localization ${PROJECT_NAME}_world)
  target_compile_definitions(test_tube_localization_node PRIVATE
    TUBE_LOCALIZATION_BIN="$<TARGET_FILE:tube_localization>")
  add_dependencies(test_tube_localization_node tube_localization pp_test_tube_depot pp_test_tube_depot_light)
  add_dependencies(tests test_tube_localization_node)
  add_rostest(test/ros/tube_localization.test DEPENDENCIES test_tube_localization_node
    ARGS test_data:=${PP_TEST_DATA})
  add_rostest(test/ros/tube_localization_light.test DEPENDENCIES test_tube_localization_node
    ARGS test_data:=${PP_TEST_DATA})

  # A synthetic mountain DEM, its skyline database (1 km x 1 km at 100 m: 121 candidates) and
  # queries rendered on candidates of the grid (the node's plumbing is under test, not the
  # matcher's sub-grid accuracy); the span, spacing and camera height are the rostest's args.
  set(PP_TEST_SKYLINE ${CMAKE_BINARY_DIR}/test_data/skyline)
  add_custom_command(OUTPUT ${PP_TEST_SKYLINE}/database.skydb
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${PP_TEST_SKYLINE}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${PP_TEST_SKYLINE}
    COMMAND skyline_render_queries --synthetic mountains --seed 7 --save-dem ${PP_TEST_SKYLINE}/dem.tif
      --out ${PP_TEST_SKYLINE}/queries --count 2 --span-m 800 --grid-spacing-m 100 --width 800 --height 400
      --camera-height-m 2 --quiet > /dev/null
    COMMAND skyline_database_build --dem ${PP_TEST_SKYLINE}/dem.tif --out ${PP_TEST_SKYLINE}/database.skydb
      --centre-x 0 --centre-y 0 --span-m 1000 --spacing-m 100 --camera-height-m 2 --quiet > /dev/null
    DEPENDS skyline_render_queries skyline_database_build
    COMMENT "Rendering the skyline test DEM, its database and queries")
  add_custom_target(pp_test_skyline DEPENDS ${PP_TEST_SKYLINE}/database.skydb)
  add_executable(test_skyline_localization_node EXCLUDE_FROM_ALL test/ros/test_skyline_localization.cpp)
  target_link_libraries(test_skyline_localization_node ${GTEST_LIBRARIES} ${PROJECT_NAME}_ros
    ${PROJECT_NAME}_skyline_localization)
  target_compile_definitions(test_skyline_localization_node PRIVATE
    SKYLINE_LOCALIZATION_BIN="$<TARGET_FILE:skyline_localization>")
  add_dependencies(test_skyline_localization_node skyline_localization pp_test_skyline)
  add_dependencies(tests test_skyline_localization_node)
  add_rostest(test/ros/skyline_localization.test DEPENDENCIES test_skyline_localization_node
    ARGS test_data:=${PP_TEST_DATA})
  add_executable(test_skyline_query_publisher_node EXCLUDE_FROM_ALL test/ros/test_skyline_query_publisher.cpp)
  target_link_libraries(test_skyline_query_publisher_node ${GTEST_LIBRARIES} ${PROJECT_NAME}_ros
    ${PROJECT_NAME}_skyline_localization)
  target_compile_definitions(test_skyline_query_publisher_node PRIVATE
    SKYLINE_QUERY_PUBLISHER_BIN="$<TARGET_FILE:skyline_query_publisher>")
  add_dependencies(test_skyline_query_publisher_node skyline_query_publisher skyline_localization pp_test_skyline)
  add_dependencies(tests test_skyline_query_publisher_node)
  add_rostest(test/ros/skyline_query_publisher.test DEPENDENCIES test_skyline_query_publisher_node
    ARGS test_data:=${PP_TEST_DATA})

  # The shipped models against their recorded scores, on slices of their synthetic test sets (same
  # generators and seeds as in models/README.md) and on the real data in ../shared/data.
  add_custom_command(OUTPUT ${PP_TEST_DATA}/depot_unseen/index.yaml
    COMMAND world_capture_grid --out ${PP_TEST_DATA}/depot_unseen --seed 12 --scale 0.25 --distances 1 --angles 100
      --heights 1.6 --lights all,west --no-depth --quiet
    DEPENDS world_capture_grid
    COMMENT "Rendering a slice of the unseen test depots")
  add_custom_command(OUTPUT ${PP_TEST_DATA}/horizons_unseen/index.csv
    COMMAND world_horizon_views --out ${PP_TEST_DATA}/horizons_unseen --views 6 --scenes 2 --seed 41 --quiet
    DEPENDS world_horizon_views
    COMMENT "Rendering a slice of the unseen test horizons")
  add_custom_target(pp_test_slices DEPENDS ${PP_TEST_DATA}/depot_unseen/index.yaml
    ${PP_TEST_DATA}/horizons_unseen/index.csv)
  # Segmentation models made by the training script in two Adam steps, each logged beside it:
  # pp_tiny_model(<name> <labelled folder's index file> <script arguments...>).
  set(PP_TEST_MODEL ${CMAKE_BINARY_DIR}/test_data/segmentation)
  function(pp_tiny_model name index)
    add_custom_command(OUTPUT ${PP_TEST_MODEL}/${name}.onnx
      COMMAND /usr/bin/python3 ${PP_SOURCE_DIR}/scripts/train_segmentation.py ${ARGN} --max-steps 2 --threads 1
        --out ${PP_TEST_MODEL}/${name}.onnx > ${PP_TEST_MODEL}_${name}.log 2>&1
      DEPENDS ${index} ${PP_SOURCE_DIR}/scripts/train_segmentation.py ${PP_SOURCE_DIR}/scripts/segmentation_models.py
      COMMENT "Training the test model ${name} (the training script for two steps)")
  endfunction()
  # The paper's Table 1 network, and the shipped rock network's architecture and schedule
  # (models/README.md), on the test depot; the sky network on the test horizons.
  pp_tiny_model(tiny ${PP_TEST_DEPOT}/index.yaml --task rock_sand_tube --arch table1 --data ${PP_TEST_DEPOT}
    --balance-sources --input-width 244 --crop 96x64 --epochs 2 --check ${PP_TEST_MODEL}/check)
  pp_tiny_model(tiny_unet ${PP_TEST_DEPOT}/index.yaml --task rock_sand_tube --arch unet --width 0.1875 --lr 1e-3
    --lr-schedule cosine --data ${PP_TEST_DEPOT} --balance-sources --input-width 244 --crop 96x64 --epochs 2
    --check ${PP_TEST_MODEL}/check_unet)
  pp_tiny_model(tiny_sky ${CMAKE_BINARY_DIR}/test_data/horizons_unseen/index.csv --task sky_terrain
    --data ${CMAKE_BINARY_DIR}/test_data/horizons_unseen --folds 3 --input-width 160 --crop 128x96 --epochs 1)
  add_custom_target(pp_test_model DEPENDS ${PP_TEST_MODEL}/tiny.onnx ${PP_TEST_MODEL}/tiny_unet.onnx
    ${PP_TEST_MODEL}/tiny_sky.onnx)
  catkin_add_gtest(test_segmentation
    test/unit/segmentation/test_evaluation.cpp
    test/unit/segmentation/test_segmenter.cpp
  )
  target_link_libraries(test_segmentation ${PROJECT_NAME}_segmentation gtest_main)
  target_compile_definitions(test_segmentation PRIVATE PP_TEST_MODEL_DIR="${PP_TEST_MODEL}")
  add_dependencies(test_segmentation pp_test_model)

  # The shipped models against their recorded scores (see the slices above).
  catkin_add_gtest(test_shipped_models test/unit/segmentation/test_shipped_models.cpp)
  target_link_libraries(test_shipped_models ${PROJECT_NAME}_segmentation gtest_main)
  target_compile_definitions(test_shipped_models PRIVATE PP_MODELS_DIR="${PP_SOURCE_DIR}/models"
    PP_TEST_DATA_DIR="${PP_TEST_DATA}" PP_SHARED_DATA_DIR="${PP_SOURCE_DIR}/../shared/data")
  add_dependencies(test_shipped_models pp_test_slices)

  add_executable(test_segmentation_node EXCLUDE_FROM_ALL test/ros/test_segmentation_node.cpp)
  target_link_libraries(test_segmentation_node ${GTEST_LIBRARIES} ${PROJECT_NAME}_ros ${PROJECT_NAME}_segmentation)
  add_dependencies(test_segmentation_node segmentation pp_test_model)
  add_dependencies(tests test_segmentation_node)
  add_rostest(test/ros/segmentation.test DEPENDENCIES test_segmentation_node ARGS test_data:=${PP_TEST_DATA})

  # A 12-frame stereo sequence (EuRoC layout and bag) for the bag-replay rostest.
  set(PP_TEST_SEQUENCE ${CMAKE_BINARY_DIR}/test_data/sequence)
  add_custom_command(OUTPUT ${PP_TEST_SEQUENCE}/sequence.bag
    COMMAND world_sequence --out ${PP_TEST_SEQUENCE} --bag ${PP_TEST_SEQUENCE}/sequence.bag
      --scene ${PP_SOURCE_DIR}/test/data/small_site.yaml --radius-x 5 --radius-y 4 --frames 12 --scale 0.5 --quiet
    DEPENDS world_sequence ${PP_SOURCE_DIR}/test/data/small_site.yaml
    COMMENT "Rendering the test sequence")
  add_custom_target(pp_test_sequence DEPENDS ${PP_TEST_SEQUENCE}/sequence.bag)
  add_executable(test_sequence_replay EXCLUDE_FROM_ALL test/ros/test_sequence_replay.cpp)
  target_link_libraries(test_sequence_replay ${GTEST_LIBRARIES} ${PROJECT_NAME}_ros)
  add_dependencies(test_sequence_replay pp_test_sequence)
  add_dependencies(tests test_sequence_replay)
  add_rostest(test/ros/sequence_replay.test DEPENDENCIES test_sequence_replay ARGS test_data:=${PP_TEST_DATA})

  # The stereo SLAM node on a 40-frame sequence (the 40 m x 50 m site, construction rig at 484x366, no
  # mast pans; about 6 s to render) replayed from a bag against its ground truth, and on bad input
  # published directly.
  set(PP_TEST_SLAM_SEQUENCE ${CMAKE_BINARY_DIR}/test_data/slam_sequence)
  add_custom_command(OUTPUT ${PP_TEST_SLAM_SEQUENCE}/sequence.bag
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${PP_TEST_SLAM_SEQUENCE}
    COMMAND world_sequence --out ${PP_TEST_SLAM_SEQUENCE} --bag ${PP_TEST_SLAM_SEQUENCE}/sequence.bag
      --rig construction --frames 40 --pan-every 0 --quiet
    DEPENDS world_sequence
    COMMENT "Rendering the stereo SLAM test sequence")
  add_custom_target(pp_test_slam_sequence DEPENDS ${PP_TEST_SLAM_SEQUENCE}/sequence.bag)
  add_executable(test_stereo_slam_node EXCLUDE_FROM_ALL test/ros/test_stereo_slam_node.cpp)
  target_link_libraries(test_stereo_slam_node ${GTEST_LIBRARIES} ${PROJECT_NAME}_ros ${PROJECT_NAME}_dense_mapping)
  add_dependencies(test_stereo_slam_node stereo_slam pp_test_slam_sequence)
  add_dependencies(tests test_stereo_slam_node)
  add_rostest(test/ros/stereo_slam.test DEPENDENCIES test_stereo_slam_node ARGS test_data:=${PP_TEST_DATA})

  # replay.launch (the SLAM sequence in a loop) and record.launch as users run them.
  set(PP_TEST_RECORD ${CMAKE_BINARY_DIR}/test_data/replay_record)
  file(MAKE_DIRECTORY ${PP_TEST_RECORD})
  add_executable(test_replay EXCLUDE_FROM_ALL test/ros/test_replay.cpp)
  target_link_libraries(test_replay ${GTEST_LIBRARIES} ${catkin_LIBRARIES})
  add_dependencies(test_replay segmentation stereo_slam pp_test_slam_sequence)
  add_dependencies(tests test_replay)
  add_rostest(test/ros/replay.test DEPENDENCIES test_replay ARGS test_data:=${PP_TEST_DATA})

  # The toolpoint servo against the simulated arm: pose setpoints and twists to the target, bad goals.
  add_rostest_gtest(test_toolpoint_servo_node test/ros/toolpoint_servo.test test/ros/test_toolpoint_servo.cpp)
  target_link_libraries(test_toolpoint_servo_node ${PROJECT_NAME}_ros ${PROJECT_NAME}_toolpoint_servoing
    ${PROJECT_NAME}_world)
  add_dependencies(test_toolpoint_servo_node simulated_arm toolpoint_servo)

  add_rostest_gtest(test_rover_frames_node test/ros/rover_frames.test test/ros/test_rover_frames.cpp)
  target_link_libraries(test_rover_frames_node ${PROJECT_NAME}_ros)
  target_compile_definitions(test_rover_frames_node PRIVATE
    ROVER_FRAMES_BIN="$<TARGET_FILE:rover_frames>" PP_SOURCE_DIR="${PP_SOURCE_DIR}")
  add_dependencies(test_rover_frames_node rover_frames)

  # The bad-input campaign: the five perception nodes on the test data above, fed malformed and
  # edge-case input; corrupt and missing files at start-up.
  add_executable(test_bad_input_campaign_node EXCLUDE_FROM_ALL test/ros/test_bad_input_campaign.cpp)
  target_link_libraries(test_bad_input_campaign_node ${GTEST_LIBRARIES} ${PROJECT_NAME}_ros
    ${PROJECT_NAME}_skyline_localization ${PROJECT_NAME}_world)
  target_compile_definitions(test_bad_input_campaign_node PRIVATE
    SEGMENTATION_BIN="$<TARGET_FILE:segmentation>" SKYLINE_LOCALIZATION_BIN="$<TARGET_FILE:skyline_localization>"
    STEREO_SLAM_BIN="$<TARGET_FILE:stereo_slam>" TUBE_LOCALIZATION_BIN="$<TARGET_FILE:tube_localization>")
  add_dependencies(test_bad_input_campaign_node pp_test_model pp_test_skyline pp_test_slam_sequence pp_test_tube_depot
    segmentation simulated_arm skyline_localization stereo_slam toolpoint_servo tube_localization)
  add_dependencies(tests test_bad_input_campaign_node)
  add_rostest(test/ros/bad_input_campaign.test DEPENDENCIES test_bad_input_campaign_node
    ARGS test_data:=${PP_TEST_DATA})
endif()
