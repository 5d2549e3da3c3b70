<launch>
  <!-- A whole cell in ROS with no hardware: the simulated cell (operator, camera, detector and
       the robot's Pick/Place/Give action servers), the snap servers and the decision layer. -->
  <arg name="scenario" default="" doc="a scenario file whose script the simulated operator follows"/>
  <arg name="cell" default="$(find pointing_cell)/cell.yaml"/>
  <node pkg="pointing_cell" type="cell_node" name="sim_cell" output="screen"
        args="sim_cell --cell $(arg cell) --scenario $(arg scenario)"/>
  <node pkg="pointing_cell" type="cell_node" name="snap" output="screen" args="snap --cell $(arg cell)"/>
  <node pkg="pointing_cell" type="cell_node" name="decision" output="screen" args="decision --cell $(arg cell)"/>
</launch>
