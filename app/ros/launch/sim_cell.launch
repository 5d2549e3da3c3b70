<launch>
  <!-- A whole cell in ROS with no hardware: the simulated cell (operator, camera, detector and
       the robot's Pick/Place/Give action servers, its joint_states and robot_description, with
       robot_state_publisher putting its links on tf), the snap servers and the decision layer, all
       on the scenario's world. A missing scenario:= is roslaunch's one-line error at launch.
       snap and decision are respawned (after a master restart they exit 75 and start again,
       registered); sim_cell is not: it plays its scenario once, and ends after a master restart
       rather than replay it. ROS_NAMESPACE=cell1 roslaunch ... puts it in a namespace. -->
  <arg name="scenario" doc="a scenario file whose script the simulated operator follows (required)"/>
  <node pkg="pointing_cell" type="cell_node" name="sim_cell" output="screen"
        args="sim_cell --scenario $(arg scenario)"/>
  <node pkg="pointing_cell" type="cell_node" name="snap" output="screen" respawn="true" respawn_delay="1"
        args="snap --scenario $(arg scenario)"/>
  <node pkg="pointing_cell" type="cell_node" name="decision" output="screen" respawn="true" respawn_delay="1"
        args="decision --scenario $(arg scenario)"/>
  <!-- the simulated Panda's links on tf, from its joint_states and robot_description (RViz's RobotModel) -->
  <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher" respawn="true"
        respawn_delay="1"/>
</launch>
