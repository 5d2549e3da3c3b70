<?xml version="1.0"?>
<package format="2">
  <name>pointing_cell_msgs</name>
  <version>0.1.0</version>
  <description>Messages and actions of the pointing cell: the reference's Snap, Pick, Place and Give
    actions (fields kept, ours added) and OpenDR's 2-D pose message layout.</description>
  <maintainer email="cell@example.com">pointing-cell</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>actionlib_msgs</depend>
</package>
