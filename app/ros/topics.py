"""The cell's topic names, shared by its nodes (the reference's names where it has them).

Every name is relative, so that ``ROS_NAMESPACE=cell1`` (or roslaunch's ``ns=``) moves a
whole cell, and two cells share one master without hearing each other; a node's own outputs
are private (``~tree`` of the decision node is ``/decision/tree``, or ``/cell1/decision/tree``).
"""

POINTERS = {"left": "gesture_pointer/left_pointer", "right": "gesture_pointer/right_pointer"}
PEOPLE = "gesture_pointer/people"  # every tracked person's points, the operator marked
MARKERS = {"left": "gesture_pointer/left_marker", "right": "gesture_pointer/right_marker"}
PROJECTION = "gesture_projection"  # what the camera node sees, drawn (rgb8)
DETECTIONS = "detections"  # DetectionArray: each detector run's objects
TRANSCRIPT = "speech_transcript"  # std_msgs/String, the reference's: a recogniser's text, confidence unknown
TRANSCRIPTS = "speech/transcript"  # Transcript: ours, with the recogniser's confidence and the stop detector's word
FEEDBACK = "feedback_text"  # std_msgs/String, the reference's: each line the cell says
ROBOT_STATE = "robot_state"  # RobotState, latched: what the robot holds, as the robot knows it
JOINT_STATES = "joint_states"  # sensor_msgs/JointState: the simulated Panda's joints (robot_state_publisher's input)
ROBOT_DESCRIPTION = "robot_description"  # a parameter: the simulated Panda's URDF, for robot_state_publisher and RViz
UTTERANCES = "cell/utterance"  # Utterance: what the decision node heard, parsed once, for the snap node
READY = "cell/ready"  # latched by each node that listens to the cell (snap, decision) once it is up
QUESTIONS = "cell/question"  # Question: the decision node's questions (text, kind, answers -> ids)
TREE = "~tree"  # TreeSnapshot, latched: the decision tree when what ran changes
COLOR = "st_cam/color/image_raw"  # the RealSense topics of the reference
DEPTH = "st_cam/aligned_depth_to_color/image_raw"
INFO = "st_cam/aligned_depth_to_color/camera_info"
POSES = "opendr/poses"  # OpenDR's 2-D poses, one message per person
