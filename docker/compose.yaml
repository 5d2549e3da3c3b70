# A cell in containers, one image (docker/Dockerfile, built from bootstrap.sh): roscore,
# perception (the gesturing node reading the RealSense device), speech (the sound device),
# snap servers, the decision layer, and a robot: the simulated one, or your MoveIt-driven Panda
# controller serving pick_action_server, place_action_server and give_action_server
# (`docker compose --profile sim up` for the simulated robot; leave the profile out and start
# yours on the same ROS master).
#
#   docker compose -f docker/compose.yaml build
#   WORKPLANE=/path/to/workplane.yaml docker compose -f docker/compose.yaml --profile sim up
#
# Host networking keeps ROS's peer-to-peer connections simple; the master is on port 11311.
x-cell: &cell
  image: pointing-cell
  network_mode: host
  environment:
    ROS_MASTER_URI: http://localhost:11311
    ROS_PACKAGE_PATH: /cell/.venv/ros
  restart: unless-stopped

services:
  roscore:
    <<: *cell
    build: {context: .., dockerfile: docker/Dockerfile}
    command: ["roscore"]

  perception:
    <<: *cell
    depends_on: [roscore]
    privileged: true                      # the RealSense on USB 3
    volumes: ["/dev/bus/usb:/dev/bus/usb", "${WORKPLANE:-./workplane.yaml}:/cell/workplane.yaml:ro"]
    command: [".venv/bin/python", "-m", "app", "ros", "gesture", "--workplane", "/cell/workplane.yaml",
              "--camera", "realsense"]

  speech:
    <<: *cell
    depends_on: [roscore]
    devices: ["/dev/snd:/dev/snd"]
    command: [".venv/bin/python", "-m", "app", "ros", "speech"]

  snap:
    <<: *cell
    depends_on: [roscore]
    command: [".venv/bin/python", "-m", "app", "ros", "snap"]

  decision:
    <<: *cell
    depends_on: [roscore, snap]
    command: [".venv/bin/python", "-m", "app", "ros", "decision"]

  robot:
    <<: *cell
    depends_on: [roscore]
    profiles: [sim]
    command: [".venv/bin/python", "-m", "app", "ros", "robot"]
