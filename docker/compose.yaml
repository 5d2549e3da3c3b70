# A cell in containers, on one ROS master: docker/Dockerfile's run-time image (pointing-cell),
# and its sim image (pointing-cell-sim: the physics) for the simulated cell and robot.
#
#   docker compose -f docker/compose.yaml build
#   SCENARIO=/cell/tests/scenarios/give_by_speech.yaml docker compose -f docker/compose.yaml --profile sim up
#   WORKPLANE=/path/to/workplane.yaml docker compose -f docker/compose.yaml --profile hardware up
#
# Always: roscore, the snap servers and the decision layer. Profile `sim`: the simulated cell
# (operator, camera, detector, the robot's Pick/Place/Give action servers and, through
# robot_state_publisher, its links on tf), following
# SCENARIO (a path inside the image), which every node takes as its world; without it the sim
# profile's nodes say what they wait for and end. Profile `hardware`: perception (the gesturing
# node reading CAMERA, the RealSense by default; WORKPLANE must name your calibrated workplane
# file) and speech (the sound device); your MoveIt-driven Panda controller serves
# pick_action_server, place_action_server and give_action_server on the same master (or add
# `robot`, the simulated one, with --profile robot).
#
# From the environment: ROS_MASTER_URI (default http://localhost:11311; the roscore service
# listens on ROS_PORT, 11311), ROS_IP / ROS_HOSTNAME (the address other hosts reach these
# nodes at), ROS_NAMESPACE (the cell's namespace), REMAPS (name:=value ..., given to every
# cell node, e.g. "st_cam/color/image_raw:=/camera/color/image_raw").
#
# The nodes start in any order: each waits for the master and the nodes it needs (bounded,
# said in the logs). On a master restart every node ends cleanly, 75 (start me again), and
# compose restarts it (restart: on-failure, the one rule: restart on any non-zero exit); the
# simulated cell ends with 0 instead: a scenario is played once, never replayed.
# Host networking keeps ROS's peer-to-peer connections simple.
x-cell: &cell
  image: pointing-cell
  network_mode: host
  environment: &env
    ROS_MASTER_URI: ${ROS_MASTER_URI:-http://localhost:11311}
    ROS_IP:                               # no value: the host's, or unset when it has none
    ROS_HOSTNAME:
    ROS_NAMESPACE:
    ROS_PACKAGE_PATH: /cell/.venv/ros
    PYTHONUNBUFFERED: "1"
    SCENARIO: ${SCENARIO:-}
    REMAPS: ${REMAPS:-}
  restart: on-failure

x-simulated: &simulated                 # the simulated nodes run on the image with the physics
  <<: *cell
  image: pointing-cell-sim
  build: {context: .., dockerfile: docker/Dockerfile, target: sim}

x-sim: &sim
  <<: *simulated
  profiles: [sim]

services:
  roscore:
    <<: *cell
    build: {context: .., dockerfile: docker/Dockerfile, target: runtime}
    command: ["sh", "-c", "exec roscore -p $${ROS_PORT:-11311}"]
    environment:
      <<: *env
      ROS_PORT: ${ROS_PORT:-11311}

  snap:
    <<: *cell
    command: ["sh", "-c", "exec .venv/bin/python -m app ros snap $${SCENARIO:+--scenario \"$$SCENARIO\"} $$REMAPS"]

  decision:
    <<: *cell
    command: ["sh", "-c", "exec .venv/bin/python -m app ros decision $${SCENARIO:+--scenario \"$$SCENARIO\"} $$REMAPS"]

  sim_cell:
    <<: *sim
    command: ["sh", "-c", "if [ -z \"$$SCENARIO\" ]; then echo 'sim_cell: waiting for nothing: set SCENARIO to a scenario file inside the image (e.g. /cell/tests/scenarios/give_by_speech.yaml)' >&2; exit 0; fi; exec .venv/bin/python -m app ros sim_cell --scenario \"$$SCENARIO\" $$REMAPS"]

  perception:
    <<: *cell
    profiles: [hardware]
    privileged: true                      # the RealSense on USB 3
    environment:
      <<: *env
      CAMERA: ${CAMERA:-realsense}         # or folder:DIR (a recording inside the image), with GESTURE_OPTIONS=--loop
      GESTURE_OPTIONS: ${GESTURE_OPTIONS:-}
    volumes:
      - /dev/bus/usb:/dev/bus/usb
      - type: bind                        # WORKPLANE must be a file that exists: never a folder made for it
        source: ${WORKPLANE:-./workplane.yaml}
        target: /cell/workplane.yaml
        read_only: true
        bind: {create_host_path: false}
    command: ["sh", "-c", "exec .venv/bin/python -m app ros gesture --workplane /cell/workplane.yaml --camera \"$$CAMERA\" $$GESTURE_OPTIONS $$REMAPS"]

  speech:
    <<: *cell
    profiles: [hardware]
    devices: ["/dev/snd:/dev/snd"]
    environment:
      <<: *env
      WAV: ${WAV:-}                         # WAV files inside the image instead of the microphone
    command: ["sh", "-c", "exec .venv/bin/python -m app ros speech $${WAV:+--wav $$WAV} $$REMAPS"]

  robot:
    <<: *simulated
    profiles: [robot]
    command: ["sh", "-c", "exec .venv/bin/python -m app ros robot --seen $$REMAPS"]   # its world: what the camera sees

  robot_state_publisher:                # the simulated Panda's links on tf (RViz's RobotModel), from the
    <<: *simulated                      # joint_states and robot_description of sim_cell or robot
    profiles: [sim, robot]
    command: ["sh", "-c", "exec /usr/lib/robot_state_publisher/robot_state_publisher $$REMAPS"]
