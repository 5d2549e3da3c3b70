<launch>
  <!-- A real cell: the gesturing node on the RealSense topics (or OpenDR's poses), the speech
       node on the microphone, the snap servers, the decision layer and a robot: the simulated one
       here, or the user's MoveIt controller serving pick_action_server, place_action_server and
       give_action_server (robot:=external). Every node is respawned: one whose master restarted
       exits 75 and starts again, registered. ROS_NAMESPACE=cell1 roslaunch ... puts the cell in a namespace. -->
  <arg name="workplane" doc="the workplane YAML from python -m app calibrate"/>
  <arg name="cell" default="$(find pointing_cell)/cell.yaml"/>
  <arg name="poses" default="false" doc="take 2-D poses from /opendr/poses instead of BlazePose"/>
  <arg name="robot" default="sim" doc="sim, or external for a controller of your own"/>
  <arg name="camera" default="" doc="realsense[:SERIAL] or folder:DIR: the gesturing node reads the camera itself
       and publishes its topics (empty: the RealSense topics come from elsewhere)"/>
  <arg name="loop" default="false" doc="with camera:=folder:DIR, play the recording over and over"/>
  <arg name="speech" default="true" doc="false: no speech node (transcripts come on speech_transcript from elsewhere)"/>
  <arg name="wav" default="" doc="WAV files (space-separated) the speech node recognises instead of the microphone"/>
  <node pkg="pointing_cell" type="cell_node" name="gesture_pointer" output="screen" respawn="true" respawn_delay="1"
        args="$(eval 'gesture --cell ' + cell + ' --workplane ' + workplane + ' --camera=' + camera
              + (' --loop' if loop else '') + (' --poses' if poses else ''))"/>
  <node pkg="pointing_cell" type="cell_node" name="speech" output="screen" respawn="true" respawn_delay="1"
        args="speech --cell $(arg cell)" if="$(eval speech and wav == '')"/>
  <!-- not respawned: a restart would play its files again, and say their commands twice -->
  <node pkg="pointing_cell" type="cell_node" name="speech" output="screen"
        args="speech --cell $(arg cell) --wav $(arg wav)" if="$(eval speech and wav != '')"/>
  <node pkg="pointing_cell" type="cell_node" name="snap" output="screen" respawn="true" respawn_delay="1"
        args="snap --cell $(arg cell)"/>
  <node pkg="pointing_cell" type="cell_node" name="decision" output="screen" respawn="true" respawn_delay="1"
        args="decision --cell $(arg cell)"/>
  <node pkg="pointing_cell" type="cell_node" name="sim_robot" output="screen" respawn="true" respawn_delay="1"
        args="robot --seen --cell $(arg cell)" if="$(eval robot == 'sim')"/>
  <!-- the simulated Panda's links on tf, from its joint_states and robot_description (RViz's RobotModel) -->
  <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher" respawn="true"
        respawn_delay="1" if="$(eval robot == 'sim')"/>
</launch>
