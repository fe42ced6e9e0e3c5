# The full skylane topology: a server, the MARL-SA learner (networked), two search/frozen-DQN
# drones, and the Python example agent in a second room. `docker-compose up` trains MARL-SA on
# near-grid9 for a short budget and leaves learning curves and summary.json in the `results`
# volume. Validated here with `docker-compose -f docker/docker-compose.yml config -q`
# (tests/integration/compose_test); this machine has no Docker engine to run it.
version: "3.8"

x-skylane: &skylane
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: skylane:latest
  environment:
    SKYLANE_MAPS_DIR: /opt/skylane/maps

services:
  server:
    <<: *skylane
    command: ["skylane-server", "--host", "0.0.0.0", "--port", "7415",
              "--config", "/opt/skylane/docker/demo-rooms.json",
              "--maps-dir", "/opt/skylane/maps"]
    ports:
      - "7415:7415"

  drone-1:
    <<: *skylane
    depends_on: [server]
    restart: on-failure
    command: ["skylane-drone", "--host", "server", "--port", "7415", "--room", "marl",
              "--drone-ids", "1", "--name", "drone-1"]

  drone-2:
    <<: *skylane
    depends_on: [server]
    restart: on-failure
    command: ["skylane-drone", "--host", "server", "--port", "7415", "--room", "marl",
              "--drone-ids", "2", "--name", "drone-2"]

  learner:
    <<: *skylane
    depends_on: [server, drone-1, drone-2]
    restart: on-failure
    command: ["skylane-learner", "--map", "/opt/skylane/maps/near-grid9.json", "--drones", "3",
              "--rounds", "3", "--episodes-per-round", "2000", "--seed", "1",
              "--method", "marl-sa", "--server", "server:7415", "--room", "marl",
              "--out", "/results"]
    volumes:
      - results:/results

  python-agent:
    <<: *skylane
    depends_on: [server]
    restart: on-failure
    command: ["python3", "/opt/skylane/client/python/example_agent.py", "--host", "server",
              "--port", "7415", "--room", "python", "--drones", "2", "--episodes", "200"]

volumes:
  results:
