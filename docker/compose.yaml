# A cell in containers, one image (docker/Dockerfile, built from bootstrap.sh), on one ROS master.
#
#   docker compose -f docker/compose.yaml build
#   docker compose -f docker/compose.yaml --profile sim up        # a whole simulated cell: no hardware
#   WORKPLANE=/path/to/workplane.yaml docker compose -f docker/compose.yaml --profile hardware up
#
# Always: roscore, the snap servers and the decision layer. Profile `sim`: the simulated cell
# (operator, camera, detector, and the robot's Pick/Place/Give action servers; SCENARIO=FILE,
# a path inside the image such as /cell/tests/scenarios/give_by_speech.yaml, gives its
# script). Profile `hardware`: perception (the gesturing node reading the RealSense; WORKPLANE
# must name your calibrated workplane file) and speech (the sound device); your MoveIt-driven
# Panda controller serves pick_action_server, place_action_server and give_action_server on
# the same master (or add `robot`, the simulated one, with --profile robot).
#
# The nodes start in any order: each waits for the master and the nodes it needs (bounded,
# said in the logs), and one whose master restarted exits 75 and is restarted here, registered.
# Host networking keeps ROS's peer-to-peer connections simple; the master is on port 11311.
x-cell: &cell
  image: pointing-cell
  network_mode: host
  environment:
    ROS_MASTER_URI: http://localhost:11311
    ROS_PACKAGE_PATH: /cell/.venv/ros
    PYTHONUNBUFFERED: "1"
  restart: unless-stopped

services:
  roscore:
    <<: *cell
    build: {context: .., dockerfile: docker/Dockerfile}
    command: ["roscore"]

  snap:
    <<: *cell
    command: [".venv/bin/python", "-m", "app", "ros", "snap"]

  decision:
    <<: *cell
    command: [".venv/bin/python", "-m", "app", "ros", "decision"]

  sim_cell:
    <<: *cell
    profiles: [sim]
    command: ["sh", "-c", "exec .venv/bin/python -m app ros sim_cell $${SCENARIO:+--scenario \"$$SCENARIO\"}"]
    environment:
      ROS_MASTER_URI: http://localhost:11311
      ROS_PACKAGE_PATH: /cell/.venv/ros
      PYTHONUNBUFFERED: "1"
      SCENARIO: ${SCENARIO:-}

  perception:
    <<: *cell
    profiles: [hardware]
    privileged: true                      # the RealSense on USB 3
    volumes:
      - /dev/bus/usb:/dev/bus/usb
      - type: bind                        # WORKPLANE must be a file that exists: never a folder made for it
        source: ${WORKPLANE:-./workplane.yaml}
        target: /cell/workplane.yaml
        read_only: true
        bind: {create_host_path: false}
    command: [".venv/bin/python", "-m", "app", "ros", "gesture", "--workplane", "/cell/workplane.yaml",
              "--camera", "realsense"]

  speech:
    <<: *cell
    profiles: [hardware]
    devices: ["/dev/snd:/dev/snd"]
    command: [".venv/bin/python", "-m", "app", "ros", "speech"]

  robot:
    <<: *cell
    profiles: [robot]
    command: [".venv/bin/python", "-m", "app", "ros", "robot"]
