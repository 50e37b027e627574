# A game's own project: nothing of Flotsam's tree, only find_package(Flotsam)
# against an install. Builds the README's embedding example, the task-system
# example and a scene file loaded into the game's world. Configured, built
# and run by tests/install/check_install.cmake from a temporary install.
cmake_minimum_required(VERSION 3.22)
project(flotsam_consumer CXX)
find_package(Flotsam REQUIRED)
add_executable(embed ${FLOTSAM_DEMOS}/embed.cpp)
target_link_libraries(embed PRIVATE flotsam::coupling)
add_executable(embed_tasks ${FLOTSAM_DEMOS}/embed_tasks.cpp)
target_link_libraries(embed_tasks PRIVATE flotsam::coupling)
add_executable(scene_in_game scene_in_game.cpp)
target_link_libraries(scene_in_game PRIVATE flotsam::scene)
