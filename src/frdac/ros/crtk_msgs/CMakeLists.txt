# crtk_msgs, generated in-tree with catkin's message macros under plain CMake (no workspace).
# The .msg files are the upstream definitions (collaborative-robotics/crtk_msgs, 1.1.0+): a real
# dVRK checks the MD5 of each definition, so they must not be edited. `operating_state.msg` is the
# pre-1.1.0 name of `OperatingState.msg` (same text, hence the same MD5).
project(crtk_msgs LANGUAGES CXX)
find_package(catkin REQUIRED COMPONENTS message_generation std_msgs)
add_message_files(DIRECTORY msg FILES OperatingState.msg operating_state.msg StringStamped.msg)
generate_messages(DEPENDENCIES std_msgs)
catkin_package(CATKIN_DEPENDS message_runtime std_msgs)
_frdac_restore_shared_libs()
